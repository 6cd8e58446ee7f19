// C++/Eigen double-precision reference of the virtual rig, run side by side
// with the fixed-point core.
//
// The reference rebuilds the continuous model of firmware/core (valve eq. 2-4,
// actuator eq. 5, oil column, specimen, end stops, PID-FF of eq. 1) on its
// own, in SI-ish double units, and discretises it exactly with Eigen's matrix
// exponential of the augmented matrix [[A B]; [0 0]] h. Only the parameter
// VALUES come from the shared plant-file parser (the one table); the
// discretisation, the controller and the stepping are independent of the
// core's conversion.
//
// For each plant file of the linear actuator given on the command line, with
// sensor noise and quantisation off, on a 0.5-100 Hz multisine (3 mm rms) and
// 0.5-100 Hz pink noise (5 mm rms), 20 s at the plant's rate: fit of core vs
// reference (>= 99.99 % required) and the maximum error in Q16.16 LSBs
// (stated, and required below 1e-3 of the reference rms). Also shows why the
// scheme is exact ZOH: forward Euler at an accepted corner is unstable.
//
// For a plant of the hydraulic actuator (valve.rated_flow_l_min > 0) the
// reference is the continuous nonlinear model of docs/plant-physics.md
// (orifice-law lands with the laminar region, compressible chambers, leakage,
// seal friction, damper and spring, spool limit, pressure clamps, end stops)
// integrated by classical RK4 at a fine fixed step (<= 5 us, RK4 is stable
// there for the stiffest chamber: see hyd_steps) with the same PID-FF in
// double, the valve command held over the tick. It runs on the standard
// reference set (ilcrig.signals.reference_set: multisine, pink, road, 20 s),
// read from --signals DIR as DIR/<name>_<rate>.txt (tests/ref/standard_set.py
// writes them), at 250, 1000 and 5000 Hz; fit >= 99.99 % required, the
// maximum error stated in Q16.16 LSBs.
#include "ref_axis.hpp" // the linear axis: Model, build, Pid, reference

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace
{

using namespace ref_axis;

// ------------------------------------------------------------------ hydraulic

// The continuous hydraulic plant, from the parameter VALUES only (its own
// derivation of areas, orifice coefficient, volumes: not rig_hyd_phys).
struct Hyd {
    double rate;
    double wv, zv, spool, lap;
    double vq1, vq2, delta, b, l1, l2, lmin1, lmin2, gl1, gl2, f1, f2, f0, p10, p20;
    double mass, half;
    bool stops, spec;
    double c[2], knee, ratio, spring;
    double fc, fs, vs, cv, band;
    bool fric;
};

struct HState {
    double xs, ws, x, v, p1, p2;
};

Hyd build_hyd(const rig_params_t &p)
{
    const double *v = p.v;
    Hyd m{};
    m.rate = v[RIG_P_RATE_HZ];
    m.wv = 2.0 * M_PI * v[RIG_P_VALVE_HZ];
    m.zv = v[RIG_P_VALVE_ZETA];
    m.spool = v[RIG_P_SPOOL_LIMIT];
    m.lap = v[RIG_P_LAP];
    const double bore = v[RIG_P_BORE] / 1000.0, rod = v[RIG_P_ROD] / 1000.0;
    const double a2 = M_PI * (bore * bore - rod * rod) / 4.0, a1 = a2 / v[RIG_P_AREA_RATIO];
    const double ps = v[RIG_P_SUPPLY] * 1e5, pr = v[RIG_P_RETURN] * 1e5, dps = ps - pr;
    const double kland = v[RIG_P_RATED_FLOW] / 60000.0 / std::sqrt(v[RIG_P_RATED_DROP] * 1e5 / 2.0);
    m.vq1 = 1000.0 * kland * std::sqrt(dps) / a1;
    m.vq2 = 1000.0 * kland * std::sqrt(dps) / a2;
    m.delta = v[RIG_P_LAMINAR] * 1e5 / dps;
    m.b = v[RIG_P_BULK] * 1e6 / dps;
    m.half = v[RIG_P_STROKE] / 2.0;
    const double v0 = v[RIG_P_HOSE_CM3] * 1e-6;
    m.lmin1 = 1000.0 * v0 / a1;
    m.lmin2 = 1000.0 * v0 / a2;
    m.l1 = m.lmin1 + m.half;
    m.l2 = m.lmin2 + m.half;
    const double cl = v[RIG_P_LEAKAGE] / 60000.0 / 1e5;
    m.gl1 = 1000.0 * cl * dps / a1;
    m.gl2 = 1000.0 * cl * dps / a2;
    m.f1 = a1 * dps;
    m.f2 = a2 * dps;
    m.f0 = (a1 - a2) * pr;
    m.p10 = std::fmin(1.0, std::fmax(0.0, (m.f2 - m.f0) / (m.f1 + m.f2)));
    m.p20 = 1.0 - m.p10;
    m.mass = v[RIG_P_MASS_KG];
    m.stops = v[RIG_P_END_STOPS] != 0.0;
    m.c[0] = v[RIG_P_SPEC_COMP] / 1000.0; // N per mm/s
    m.c[1] = v[RIG_P_SPEC_REB] / 1000.0;
    m.spec = m.c[0] > 0.0 || m.c[1] > 0.0;
    m.knee = v[RIG_P_SPEC_KNEE] > 0.0 ? v[RIG_P_SPEC_KNEE] : 1e300;
    m.ratio = v[RIG_P_SPEC_KNEE] > 0.0 ? v[RIG_P_SPEC_RATIO] : 1.0;
    m.spring = v[RIG_P_SPEC_SPRING];
    m.fc = v[RIG_P_FRIC_C];
    m.fs = v[RIG_P_FRIC_S] > 0.0 ? v[RIG_P_FRIC_S] : m.fc;
    m.vs = v[RIG_P_FRIC_VS];
    m.cv = v[RIG_P_FRIC_VISC] / 1000.0;
    m.band = v[RIG_P_FRIC_BAND];
    m.fric = m.fs > 0.0 || m.cv > 0.0;
    return m;
}

double hs(const Hyd &m, double y) // the regularised square root
{
    if (y >= m.delta)
        return std::sqrt(y);
    const double t = y / m.delta;
    return std::sqrt(m.delta) * t * (5.0 - t * t) / 4.0;
}

double hyd_specimen(const Hyd &m, double x, double v)
{
    double f = 0.0;
    if (m.spec) {
        const double c = m.c[v >= 0.0 ? 0 : 1], av = std::fabs(v);
        const double mag = av <= m.knee ? c * av : c * m.knee + m.ratio * c * (av - m.knee);
        f = v >= 0.0 ? -mag : mag;
    }
    return f - m.spring * x;
}

double hyd_friction(const Hyd &m, double v)
{
    if (!m.fric)
        return 0.0;
    const double sat = std::fmax(-1.0, std::fmin(1.0, v / m.band));
    const double r = v / m.vs;
    const double strib = std::fabs(r) < 256.0 ? (m.fs - m.fc) / (1.0 + r * r) : 0.0;
    return -(m.fc + strib) * sat - m.cv * v;
}

void hyd_rhs(const Hyd &m, const HState &s, double u, HState &d)
{
    d.xs = m.wv * s.ws;
    d.ws = m.wv * (u - s.xs - 2.0 * m.zv * s.ws);
    const double p1 = std::fmin(1.0, std::fmax(0.0, s.p1)),
                 p2 = std::fmin(1.0, std::fmax(0.0, s.p2));
    const double ap = std::fmax(0.0, s.xs - m.lap), am = std::fmax(0.0, -s.xs - m.lap);
    const double q1 = m.vq1 * (ap * hs(m, 1.0 - p1) - am * hs(m, p1));
    const double q2 = m.vq2 * (am * hs(m, 1.0 - p2) - ap * hs(m, p2));
    const double len1 = std::fmax(m.l1 + s.x, m.lmin1), len2 = std::fmax(m.l2 - s.x, m.lmin2);
    d.p1 = m.b * (q1 - s.v - m.gl1 * (p1 - p2)) / len1;
    d.p2 = m.b * (q2 + s.v + m.gl2 * (p1 - p2)) / len2;
    const double f =
        m.f1 * p1 - m.f2 * p2 + m.f0 + hyd_specimen(m, s.x, s.v) + hyd_friction(m, s.v);
    d.v = 1000.0 * f / m.mass;
    d.x = s.v;
}

HState hadd(const HState &a, const HState &k, double h)
{
    return { a.xs + h * k.xs, a.ws + h * k.ws, a.x + h * k.x,
             a.v + h * k.v,   a.p1 + h * k.p1, a.p2 + h * k.p2 };
}

void hyd_limits(const Hyd &m, HState &s)
{
    if (s.xs >= m.spool) {
        s.xs = m.spool;
        s.ws = std::fmin(s.ws, 0.0);
    } else if (s.xs <= -m.spool) {
        s.xs = -m.spool;
        s.ws = std::fmax(s.ws, 0.0);
    }
    s.p1 = std::fmin(1.0, std::fmax(0.0, s.p1));
    s.p2 = std::fmin(1.0, std::fmax(0.0, s.p2));
    if (m.stops) {
        if (s.x >= m.half) {
            s.x = m.half;
            s.v = std::fmin(s.v, 0.0);
        } else if (s.x <= -m.half) {
            s.x = -m.half;
            s.v = std::fmax(s.v, 0.0);
        }
    }
}

// RK4 steps per tick: at most 5 us, and h lambda <= 1 for the stiffest
// pressure (laminar slope of two fully open lands into the shortest chamber)
// and the friction band (RK4's real-axis stability limit is 2.78).
unsigned hyd_steps(const Hyd &m)
{
    const double kmax =
        2.0 * 1.25 / std::sqrt(m.delta) * std::fmax(m.vq1, m.vq2) * (m.spool + std::fabs(m.lap)) +
        std::fmax(m.gl1, m.gl2);
    const double lam_p = m.b * kmax / std::fmin(m.lmin1, m.lmin2);
    const double dmax = m.cv + (m.fric ? m.fs / m.band : 0.0) + std::fmax(m.c[0], m.c[1]);
    const double lam = std::fmax(lam_p, 1000.0 * dmax / m.mass);
    const double h = std::fmin(5e-6, 1.0 / lam);
    return static_cast<unsigned>(std::ceil(1.0 / (m.rate * h)));
}

std::vector<double> hyd_reference(const Hyd &m, Pid pid, const std::vector<double> &r)
{
    std::vector<double> out(r.size());
    HState s{ 0.0, 0.0, 0.0, 0.0, m.p10, m.p20 };
    const unsigned n = hyd_steps(m);
    const double h = 1.0 / (m.rate * n);
    double meas = 0.0;
    for (size_t k = 0; k < r.size(); ++k) {
        const double u = pid.step(r[k], meas);
        for (unsigned j = 0; j < n; ++j) {
            HState k1, k2, k3, k4;
            hyd_rhs(m, s, u, k1);
            hyd_rhs(m, hadd(s, k1, h / 2), u, k2);
            hyd_rhs(m, hadd(s, k2, h / 2), u, k3);
            hyd_rhs(m, hadd(s, k3, h), u, k4);
            s.xs += h / 6 * (k1.xs + 2 * k2.xs + 2 * k3.xs + k4.xs);
            s.ws += h / 6 * (k1.ws + 2 * k2.ws + 2 * k3.ws + k4.ws);
            s.x += h / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
            s.v += h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
            s.p1 += h / 6 * (k1.p1 + 2 * k2.p1 + 2 * k3.p1 + k4.p1);
            s.p2 += h / 6 * (k1.p2 + 2 * k2.p2 + 2 * k3.p2 + k4.p2);
            hyd_limits(m, s);
        }
        meas = s.x;
        out[k] = meas;
    }
    return out;
}

std::vector<double> scale_rms(std::vector<double> x, double rms)
{
    double s = 0;
    for (double v : x)
        s += v * v;
    const double k = rms / std::sqrt(s / x.size());
    for (double &v : x)
        v *= k;
    return x;
}

std::vector<double> taper(std::vector<double> x, double rate)
{
    const size_t nt = static_cast<size_t>(0.5 * rate);
    for (size_t i = 0; i < nt && i < x.size(); ++i) {
        const double w = 0.5 - 0.5 * std::cos(M_PI * i / nt);
        x[i] *= w;
        x[x.size() - 1 - i] *= w;
    }
    return x;
}

// 0.5-100 Hz multisine, Schroeder phases, 20 s.
std::vector<double> multisine(double rate)
{
    const size_t n = static_cast<size_t>(20.0 * rate);
    std::vector<double> x(n, 0.0);
    const int k0 = 10, k1 = 2000; // lines at k * 0.05 Hz
    const int nl = k1 - k0 + 1;
    for (int k = k0; k <= k1; ++k) {
        const int j = k - k0 + 1;
        const double ph = -M_PI * j * (j - 1) / nl;
        for (size_t i = 0; i < n; ++i)
            x[i] += std::cos(2.0 * M_PI * k * 0.05 * i / rate + ph);
    }
    return scale_rms(taper(x, rate), 3.0);
}

// Pink noise (Kellet's filter of Gaussian white noise), band-passed 0.5-100 Hz, 20 s.
std::vector<double> pink(double rate)
{
    const size_t n = static_cast<size_t>(20.0 * rate);
    std::mt19937 gen(0);
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<double> x(n);
    double b0 = 0, b1 = 0, b2 = 0, b3 = 0, b4 = 0, b5 = 0, b6 = 0;
    const double ahp = std::exp(-2.0 * M_PI * 0.5 / rate),
                 alp = std::exp(-2.0 * M_PI * 100.0 / rate);
    double hp = 0, prev = 0, lp1 = 0, lp2 = 0;
    for (size_t i = 0; i < n; ++i) {
        const double w = g(gen);
        b0 = 0.99886 * b0 + w * 0.0555179;
        b1 = 0.99332 * b1 + w * 0.0750759;
        b2 = 0.96900 * b2 + w * 0.1538520;
        b3 = 0.86650 * b3 + w * 0.3104856;
        b4 = 0.55000 * b4 + w * 0.5329522;
        b5 = -0.7616 * b5 - w * 0.0168980;
        const double pk = b0 + b1 + b2 + b3 + b4 + b5 + b6 + w * 0.5362;
        b6 = w * 0.115926;
        hp = ahp * (hp + pk - prev);
        prev = pk;
        lp1 = alp * lp1 + (1 - alp) * hp;
        lp2 = alp * lp2 + (1 - alp) * lp1;
        x[i] = lp2;
    }
    return scale_rms(taper(x, rate), 5.0);
}

template <class Ref>
int compare(const char *plant, const char *name, const rig_coeffs_t &c, const Ref &run,
            const std::vector<double> &r, bool max_rule)
{
    std::vector<int32_t> rq(r.size());
    std::vector<double> rr(r.size());
    for (size_t i = 0; i < r.size(); ++i) {
        rq[i] = static_cast<int32_t>(std::lrint(r[i] * 65536.0));
        rr[i] = rq[i] / 65536.0; // both see the same quantised reference
    }
    const std::vector<double> xr = run(rr);
    rig_loop_t loop;
    rig_loop_init(&loop, &c);
    double se = 0, sr = 0, maxe = 0;
    for (size_t i = 0; i < r.size(); ++i) {
        rig_loop_out_t out;
        rig_loop_step(&loop, static_cast<uint32_t>(i), rq[i], &out);
        const double e = out.pos_mm_q16 / 65536.0 - xr[i];
        se += e * e;
        sr += xr[i] * xr[i];
        maxe = std::fmax(maxe, std::fabs(e));
    }
    const double fit = 100.0 * (1.0 - se / sr);
    const double lsb = maxe * 65536.0;
    const double rms = std::sqrt(sr / r.size());
    const bool ok = fit >= 99.99 && (!max_rule || maxe < 1e-3 * rms);
    std::printf("%-20s %4u Hz %-9s fit core vs reference %.6f %%  max error %.0f LSB (%.3g mm, rms "
                "%.2f mm)  %s\n",
                plant, c.rate_hz, name, fit, lsb, maxe, rms, ok ? "ok" : "FAIL");
    return ok ? 0 : 1;
}

// Forward Euler I + A h versus exact ZOH at an accepted corner of the ranges.
// Spectral radius by Gelfand's formula, rho(M) = lim ||M^k||^(1/k), with
// k = 2^60 reached by repeated squaring (each square renormalised, its log
// scale carried): exact to ~1e-15 relative for these 6 x 6 matrices. It
// replaces Eigen's eigenvalues() and a matrix log of Ad, about 2 min of
// compile; forward Euler now steps the model's own A (the log's principal
// branch aliased the 2 kHz oil pole at 250 Hz: radius 12.3 for 50.2).
double spectral_radius(const Mat &m)
{
    Mat p = m;
    double log_scale = 0.0; // p * exp(log_scale) = M^(2^k), per 2^k
    double inv_k = 1.0;
    for (int k = 0; k < 60; ++k) {
        const double s = p.cwiseAbs().maxCoeff();
        if (s == 0.0) {
            return 0.0; // nilpotent
        }
        log_scale += std::log(s) * inv_k;
        p = (p / s) * (p / s);
        inv_k *= 0.5;
    }
    return std::exp(log_scale + std::log(p.cwiseAbs().maxCoeff()) * inv_k);
}

int euler_check()
{
    rig_params_t p;
    rig_params_defaults(&p);
    p.v[RIG_P_RATE_HZ] = 250;
    p.v[RIG_P_SUBSTEPS] = 1;
    p.v[RIG_P_VALVE_HZ] = 1000;
    p.v[RIG_P_OIL_HZ] = 2000;
    const Model m = build(p);
    const Mat fe = Mat::Identity() + m.A * m.h;
    const double rho_fe = spectral_radius(fe);
    Mat ad = m.Ad;
    ad(3, 3) = 0.0; // drop the pure integrator x (eigenvalue 1 in both)
    Mat fe2 = fe;
    fe2(3, 3) = 0.0;
    const double rho_zoh = spectral_radius(ad);
    const double rho_fe2 = spectral_radius(fe2);
    std::printf("250 Hz x 1 substep, valve 1 kHz, oil 2 kHz: spectral radius forward Euler %.3g, "
                "exact ZOH %.6f (x integrator excluded; with it FE %.3g)\n",
                rho_fe2, rho_zoh, rho_fe);
    return (rho_fe2 > 1.0 && rho_zoh < 1.0) ? 0 : 1;
}

} // namespace

int main(int argc, char **argv)
{
    int first = 1;
    std::string signals;
    if (argc > 2 && std::string(argv[1]) == "--signals") {
        signals = argv[2];
        first = 3;
    }
    if (argc <= first) {
        std::fprintf(stderr, "usage: ref_vs_core [--signals DIR] PLANT.ini...\n");
        return 2;
    }
    int bad = euler_check();
    for (int i = first; i < argc; ++i) {
        rig_params_t p;
        char err[RIG_PARAMS_ERR_LEN];
        if (rig_params_load(&p, argv[i], err, sizeof err) != 0) {
            std::fprintf(stderr, "%s\n", err);
            return 2;
        }
        p.v[RIG_P_SENSOR_BITS] = 0; // noise and quantisation off
        p.v[RIG_P_SENSOR_NOISE] = 0;
        std::string base = argv[i];
        base = base.substr(base.find_last_of('/') + 1);
        static rig_coeffs_t c;
        if (p.v[RIG_P_RATED_FLOW] == 0.0) {
            if (rig_params_to_coeffs(&p, &c, err, sizeof err) != 0) {
                std::fprintf(stderr, "%s\n", err);
                return 2;
            }
            const Model m = build(p);
            const Pid pid(p, m.vmax);
            auto run = [&m, &pid](const std::vector<double> &r) { return reference(m, pid, r); };
            bad |= compare(base.c_str(), "multisine", c, run, multisine(m.rate), true);
            bad |= compare(base.c_str(), "pink", c, run, pink(m.rate), true);
            continue;
        }
        if (signals.empty()) {
            std::fprintf(stderr, "ref_vs_core: %s is hydraulic: --signals DIR needed\n", argv[i]);
            return 2;
        }
        for (int rate : { 250, 1000, 5000 }) {
            p.v[RIG_P_RATE_HZ] = rate;
            if (rig_params_to_coeffs(&p, &c, err, sizeof err) != 0) {
                std::fprintf(stderr, "%s\n", err);
                return 2;
            }
            const Hyd m = build_hyd(p);
            const Pid pid(p, c.v_max_um_s / 1000.0); // the no-load velocity kff refers to
            auto run = [&m, &pid](const std::vector<double> &r) {
                return hyd_reference(m, pid, r);
            };
            std::printf("%-20s %4d Hz: core %u substeps, reference RK4 %u steps per tick\n",
                        base.c_str(), rate, c.substeps, hyd_steps(m));
            for (const char *name : { "multisine", "pink", "road" }) {
                const std::string f = signals + "/" + name + "_" + std::to_string(rate) + ".txt";
                bad |= compare(base.c_str(), name, c, run, read_signal(f), false);
            }
        }
    }
    return bad;
}
