// ref_axis.hpp - the linear axis of the double-precision reference (tests/ref):
// valve eq. 2-4, actuator eq. 5, the oil column, the specimen damper and the
// end stops of firmware/core, rebuilt from the parameter VALUES of the shared
// plant-file parser (rig_params_t), and the PID-FF of eq. 1 in double.
//
// Model holds the continuous state matrix A and input column B (state xs, ws,
// v, x, d, wd; mm, mm/s, valve command dimensionless) and their exact ZOH over
// one substep (Ad, Bd: Eigen's matrix exponential of [[A B]; [0 0]] h);
// reference() runs the closed loop with it (ref_vs_core.cpp). The coupled
// four-poster reference (ref_coupled.cpp) integrates A, B plus the platen
// force term of eq. 5 (deriv_ext) by RK4 instead, together with the specimen.
#ifndef REF_AXIS_HPP
#define REF_AXIS_HPP

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions> // exp() of the ZOH

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

extern "C" {
#include "rig_coeffs.h"
}

namespace ref_axis
{

constexpr int N = 6; // xs, ws, v, x, d, wd  (ws = spool velocity / wn; wd = (v_m - v) / wo)
using Mat = Eigen::Matrix<double, N, N>;
using Vec = Eigen::Matrix<double, N, 1>;

struct Model {
    double rate, h, vmax, spool, half, mass, tau;
    unsigned sub;
    bool oil, stops, spec;
    double wo, c[2], knee, ratio;
    Mat A; // continuous-time state matrix (s^-1)
    Vec B; // continuous-time input column (valve command, s^-1)
    Mat Ad;
    Vec Bd;
};

inline Model build(const rig_params_t &p)
{
    const double *v = p.v;
    Model m{};
    m.rate = v[RIG_P_RATE_HZ];
    m.sub = static_cast<unsigned>(v[RIG_P_SUBSTEPS]);
    m.h = 1.0 / (m.rate * m.sub);
    m.vmax = v[RIG_P_VMAX];
    m.spool = v[RIG_P_SPOOL_LIMIT];
    m.half = v[RIG_P_STROKE] / 2.0;
    m.mass = v[RIG_P_MASS_KG];
    m.tau = v[RIG_P_TAU_MS] * 1e-3;
    m.stops = v[RIG_P_END_STOPS] != 0.0;
    m.oil = v[RIG_P_OIL_HZ] > 0.0;
    m.wo = 2.0 * M_PI * v[RIG_P_OIL_HZ];
    m.c[0] = v[RIG_P_SPEC_COMP];
    m.c[1] = v[RIG_P_SPEC_REB];
    m.spec = m.c[0] > 0.0 || m.c[1] > 0.0;
    m.knee = v[RIG_P_SPEC_KNEE] > 0.0 ? v[RIG_P_SPEC_KNEE] : 1e300;
    m.ratio = v[RIG_P_SPEC_KNEE] > 0.0 ? v[RIG_P_SPEC_RATIO] : 1.0;
    const double wv = 2.0 * M_PI * v[RIG_P_VALVE_HZ], zv = v[RIG_P_VALVE_ZETA];
    const double zo = v[RIG_P_OIL_ZETA];
    Eigen::Matrix<double, N + 1, N + 1> aug = Eigen::Matrix<double, N + 1, N + 1>::Zero();
    aug(0, 1) = wv;
    aug(1, 0) = -wv;
    aug(1, 1) = -2.0 * zv * wv;
    aug(1, N) = wv; // input u
    aug(2, 0) = m.vmax / m.tau;
    aug(2, 2) = -1.0 / m.tau;
    aug(3, 2) = 1.0;
    if (m.oil) {
        aug(4, 5) = m.wo;
        aug(5, 4) = -m.wo;
        aug(5, 5) = -2.0 * zo * m.wo;
        aug(5, 0) = -m.vmax / (m.tau * m.wo);
        aug(5, 2) = 1.0 / (m.tau * m.wo);
    }
    m.A = aug.topLeftCorner<N, N>();
    m.B = aug.topRightCorner<N, 1>();
    const Eigen::Matrix<double, N + 1, N + 1> e = (aug * m.h).exp();
    m.Ad = e.topLeftCorner<N, N>();
    m.Bd = e.topRightCorner<N, 1>();
    return m;
}

// The PID-FF of eq. 1 in double (rig_pid.h: conditional integration, the
// derivative on the filtered measurement, the output clamp), one call per tick.
struct Pid {
    double rate, kp, ki, kd, kff, a_d, lim, vmax;
    double prev_r = 0.0, prev_m = 0.0, df = 0.0, integ = 0.0;

    Pid(const rig_params_t &p, double v_max)
        : rate(p.v[RIG_P_RATE_HZ]), kp(p.v[RIG_P_KP]), ki(p.v[RIG_P_KI]), kd(p.v[RIG_P_KD]),
          kff(p.v[RIG_P_KFF]), a_d(rate / (rate + 2.0 * M_PI * p.v[RIG_P_DFILT_HZ])),
          lim(p.v[RIG_P_OUT_LIMIT]), vmax(v_max)
    {
    }

    double step(double r, double meas)
    {
        const double e = r - meas;
        const double dr = r - prev_r, dx = meas - prev_m;
        prev_r = r;
        prev_m = meas;
        df = a_d * df + (1.0 - a_d) * dx;
        const double pdff = kp * e + kff * rate / vmax * dr - kd * rate * df;
        const double di = ki / rate * e;
        const double i_new = std::fmax(-lim, std::fmin(lim, integ + di));
        double u = pdff + i_new;
        if ((u > lim && di > 0) || (u < -lim && di < 0)) {
            u = pdff + integ;
        } else {
            integ = i_new;
        }
        return std::fmax(-lim, std::fmin(lim, u));
    }
};

// The spool's travel limit (eq. 4), after each step: the spool held at
// +-spool_limit with its velocity not pushing further.
template <class Z> void spool_limit(const Model &m, Z &&z)
{
    if (z(0) >= m.spool) {
        z(0) = m.spool;
        z(1) = std::fmin(z(1), 0.0);
    } else if (z(0) <= -m.spool) {
        z(0) = -m.spool;
        z(1) = std::fmax(z(1), 0.0);
    }
}

// Closed loop in double; returns the mass position per tick.
inline std::vector<double> reference(const Model &m, Pid pid, const std::vector<double> &r)
{
    std::vector<double> out(r.size());
    Vec z = Vec::Zero();
    double meas = 0.0;
    const double one_e = (1.0 - std::exp(-m.h / m.tau)) * m.tau;
    for (size_t n = 0; n < r.size(); ++n) {
        const double u = pid.step(r[n], meas);
        for (unsigned k = 0; k < m.sub; ++k) {
            z = m.Ad * z + m.Bd * u;
            spool_limit(m, z);
            if (m.spec) { // implicit held-force step, as documented in rig_actuator.h
                const double vv = z(2);
                const int s = vv >= 0 ? 0 : 1;
                const bool high = std::fabs(vv) > m.knee;
                const double ci = high ? m.ratio * m.c[s] : m.c[s];
                const double f0 =
                    high ? (s == 0 ? 1.0 : -1.0) * (1.0 - m.ratio) * m.c[s] * m.knee : 0.0;
                z(2) = (vv - one_e * f0 / m.mass) / (1.0 + one_e * ci / m.mass);
            }
            if (m.stops) {
                if (z(3) >= m.half) {
                    z(3) = m.half;
                    z(2) = std::fmin(z(2), 0.0);
                } else if (z(3) <= -m.half) {
                    z(3) = -m.half;
                    z(2) = std::fmax(z(2), 0.0);
                }
                if (m.oil && std::fabs(z(3) + z(4)) > m.half) {
                    z(4) = (z(3) + z(4) > 0 ? m.half : -m.half) - z(3);
                    z(5) = 0.0;
                }
            }
        }
        meas = z(3) + (m.oil ? z(4) : 0.0);
        out[n] = meas;
    }
    return out;
}

// eq. 5 with an external force F (N, +x) on the piston, oil column off:
// M v' = (M/tau)(v_max x_s - v) + F, so v' (mm/s^2) gets 1000 F / M
// (docs/plant-physics.md "External force on the piston").
inline Vec deriv_ext(const Model &m, const Vec &z, double u, double f_n)
{
    Vec d = m.A * z + m.B * u;
    d(2) += 1000.0 * f_n / m.mass;
    return d;
}

// A signal file of tests/ref/standard_set.py: one sample (mm) a line.
inline std::vector<double> read_signal(const std::string &path)
{
    std::FILE *f = std::fopen(path.c_str(), "r");
    std::vector<double> x;
    if (f == nullptr) {
        std::fprintf(stderr, "cannot open %s\n", path.c_str());
        std::exit(2);
    }
    double v;
    while (std::fscanf(f, "%lf", &v) == 1) {
        x.push_back(v);
    }
    std::fclose(f);
    return x;
}

} // namespace ref_axis

#endif // REF_AXIS_HPP
