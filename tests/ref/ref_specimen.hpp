// ref_specimen.hpp - the C++/Eigen double-precision reference of the coupled
// specimen of issue #18: a rigid body on 2..4 corners, each on its platen.
//
// SI units throughout (m, m/s, rad, N, kg). Two kinds, one model:
//  - a beam (unsprung_kg = 0 at every corner): the body corner i at
//    z_b,i = z + x_i theta + y_i phi sits on platen i through a spring and
//    damper, F_i = k_i (p_i - z_b,i) + D_i(dp_i - dz_b,i); the platen takes -F_i;
//  - a car (unsprung_kg > 0): a wheel u_i between the corner's suspension,
//    F_s,i = k_i (u_i - z_b,i) + D_i(du_i - dz_b,i), and a tyre on the platen
//    that only pushes, F_t,i = max(-F0_i, k_t,i (p_i - u_i)) about the static
//    equilibrium (F0_i the static tyre load: a tyre that would pull has lifted
//    off); the platen takes -F_t,i.
// m z'' = sum F, I_y theta'' = sum x_i F, I_x phi'' = sum y_i F (F the corner
// forces on the body), m_u u_i'' = F_t,i - F_s,i. D is the damper law of the
// actuator's specimen (compression c_c for v >= 0, rebound c_r below, a knee
// with the slope ratio beyond it), v = the corner's compression velocity.
// Small motions about the static equilibrium: gravity only preloads.
//
// Integrated by classical RK4 at a fixed step with the platen motion given as
// a function of time, independent of the core's discretisation. The linearised
// modes (mean damping, platens held) come from Eigen's eigen-solver.
#ifndef REF_SPECIMEN_HPP
#define REF_SPECIMEN_HPP

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <functional>
#include <vector>

namespace ref
{

constexpr double GRAVITY_M_S2 = 9.81;

struct Damper {
    double c_comp = 0, c_reb = 0; // N s/m
    double knee_m_s = 0;          // 0 = no knee
    double ratio = 1;             // slope above the knee / below it

    double force(double v) const
    {
        const double c = (v >= 0) ? c_comp : c_reb;
        if (knee_m_s <= 0 || std::fabs(v) <= knee_m_s) {
            return c * v;
        }
        const double k = std::copysign(knee_m_s, v);
        return c * k + ratio * c * (v - k);
    }
    double mean() const { return 0.5 * (c_comp + c_reb); }
};

struct Corner {
    double x_m = 0, y_m = 0; // lever arms from the centre of mass
    double unsprung_kg = 0;  // 0: a beam corner (no wheel)
    double spring_n_m = 0;   // suspension (car) or corner spring (beam)
    Damper damper;           // in parallel with the spring
    double tyre_n_m = 0;     // car only
};

struct Body {
    double mass_kg = 0, pitch_kgm2 = 0, roll_kgm2 = 0; // roll 0: no roll DOF used
    std::vector<Corner> corner;                        // 2..4

    bool car() const { return corner.front().unsprung_kg > 0; }
    int n() const { return static_cast<int>(corner.size()); }
    // generalised coordinates: z, theta, phi, then one wheel per car corner
    int dof() const { return 3 + (car() ? n() : 0); }
};

// Static tyre loads of a car (N, per corner) from the linear statics under
// gravity, platens at 0: K q = G, F0_i = -k_t,i u_i. Zero for a beam corner.
inline std::vector<double> static_tyre_loads(const Body &b);

class Specimen
{
  public:
    explicit Specimen(const Body &b);

    // The state: q (dof) then dq (dof).
    Eigen::VectorXd state;
    // The platens' motion: positions and velocities at time t.
    using Platens = std::function<void(double t, Eigen::VectorXd &p, Eigen::VectorXd &dp)>;

    // One RK4 step of h seconds from time t.
    void step(double t, double h, const Platens &platens);
    // Accelerations of the remote sensors at time t (m/s^2, per corner): the
    // spindle u_i'' of a car, the body corner z_b,i'' of a beam.
    Eigen::VectorXd sensors(double t, const Platens &platens) const;
    // Forces on the platens at time t (N, per corner).
    Eigen::VectorXd platen_forces(double t, const Platens &platens) const;
    // True for each corner whose tyre is off the platen at time t.
    std::vector<bool> lifted(double t, const Platens &platens) const;

    // Linearised modes, platens held, mean damping: natural frequency (Hz)
    // and damping ratio of each oscillating mode, by frequency.
    std::vector<std::pair<double, double>> modes() const;

    const Body &body() const { return b_; }

    // Derivative of a state s with the platens at p, dp, and the forces on
    // the platens on the way (f_platen may be null): for a caller that
    // integrates the specimen together with its actuators (ref_coupled.cpp).
    Eigen::VectorXd deriv(const Eigen::VectorXd &s, const Eigen::VectorXd &p,
                          const Eigen::VectorXd &dp, Eigen::VectorXd *f_platen) const;
    // The remote sensors (as sensors()) of the derivative ds of a state.
    Eigen::VectorXd sensors_of(const Eigen::VectorXd &ds) const
    {
        const int n = b_.n(), d = b_.dof();
        const Eigen::VectorXd acc = ds.tail(d);
        return b_.car() ? Eigen::VectorXd(acc.segment(3, n)) : Eigen::VectorXd(t_ * acc.head(3));
    }

  private:
    Body b_;
    std::vector<double> f0_;
    Eigen::MatrixXd t_; // corner map: z_b = T [z theta phi]
    Eigen::VectorXd mass_;
};

// ---- implementation (header-only: one test executable includes it)

inline std::vector<double> static_tyre_loads(const Body &b)
{
    const int n = b.n(), d = b.dof();
    std::vector<double> f0(static_cast<size_t>(n), 0.0);
    if (!b.car()) {
        return f0;
    }
    Eigen::MatrixXd k = Eigen::MatrixXd::Zero(d, d);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(d);
    for (int i = 0; i < n; ++i) {
        const Corner &c = b.corner[static_cast<size_t>(i)];
        Eigen::VectorXd dd = Eigen::VectorXd::Zero(d); // suspension deflection u - z_b
        dd(0) = -1;
        dd(1) = -c.x_m;
        dd(2) = -c.y_m;
        dd(3 + i) = 1;
        k += c.spring_n_m * dd * dd.transpose();
        k(3 + i, 3 + i) += c.tyre_n_m;
        g(3 + i) = -c.unsprung_kg * GRAVITY_M_S2;
    }
    g(0) = -b.mass_kg * GRAVITY_M_S2;
    if (b.roll_kgm2 <= 0) { // no roll DOF: phi held at 0
        k.row(2).setZero();
        k.col(2).setZero();
        k(2, 2) = 1;
    }
    const Eigen::VectorXd q = k.ldlt().solve(g);
    for (int i = 0; i < n; ++i) {
        f0[static_cast<size_t>(i)] = -b.corner[static_cast<size_t>(i)].tyre_n_m * q(3 + i);
    }
    return f0;
}

inline Specimen::Specimen(const Body &b) : b_(b), f0_(static_tyre_loads(b))
{
    const int n = b.n(), d = b.dof();
    state = Eigen::VectorXd::Zero(2 * d);
    t_ = Eigen::MatrixXd(n, 3);
    for (int i = 0; i < n; ++i) {
        const Corner &c = b.corner[static_cast<size_t>(i)];
        t_(i, 0) = 1;
        t_(i, 1) = c.x_m;
        t_(i, 2) = (b.roll_kgm2 > 0) ? c.y_m : 0.0;
    }
    mass_ = Eigen::VectorXd(d);
    mass_(0) = b.mass_kg;
    mass_(1) = b.pitch_kgm2;
    mass_(2) = (b.roll_kgm2 > 0) ? b.roll_kgm2 : 1.0; // no roll: phi stays 0 (no force)
    for (int i = 0; b.car() && i < n; ++i) {
        mass_(3 + i) = b.corner[static_cast<size_t>(i)].unsprung_kg;
    }
}

inline Eigen::VectorXd Specimen::deriv(const Eigen::VectorXd &s, const Eigen::VectorXd &p,
                                       const Eigen::VectorXd &dp, Eigen::VectorXd *f_platen) const
{
    const int n = b_.n(), d = b_.dof();
    const Eigen::VectorXd q = s.head(d), dq = s.tail(d);
    const Eigen::VectorXd zb = t_ * q.head(3), dzb = t_ * dq.head(3);
    Eigen::VectorXd force = Eigen::VectorXd::Zero(d);
    for (int i = 0; i < n; ++i) {
        const Corner &c = b_.corner[static_cast<size_t>(i)];
        double f_body, f_pl;
        if (b_.car()) {
            const double u = q(3 + i), du = dq(3 + i);
            const double fs = c.spring_n_m * (u - zb(i)) + c.damper.force(du - dzb(i));
            const double ft = std::max(-f0_[static_cast<size_t>(i)], c.tyre_n_m * (p(i) - u));
            force(3 + i) += ft - fs;
            f_body = fs;
            f_pl = -ft;
        } else {
            f_body = c.spring_n_m * (p(i) - zb(i)) + c.damper.force(dp(i) - dzb(i));
            f_pl = -f_body;
        }
        force.head(3) += f_body * t_.row(i).transpose();
        if (f_platen != nullptr) {
            (*f_platen)(i) = f_pl;
        }
    }
    Eigen::VectorXd ds(2 * d);
    ds.head(d) = dq;
    ds.tail(d) = force.cwiseQuotient(mass_);
    return ds;
}

inline void Specimen::step(double t, double h, const Platens &platens)
{
    const int n = b_.n();
    Eigen::VectorXd p(n), dp(n);
    auto f = [&](double tt, const Eigen::VectorXd &s) {
        platens(tt, p, dp);
        return deriv(s, p, dp, nullptr);
    };
    const Eigen::VectorXd k1 = f(t, state);
    const Eigen::VectorXd k2 = f(t + h / 2, state + h / 2 * k1);
    const Eigen::VectorXd k3 = f(t + h / 2, state + h / 2 * k2);
    const Eigen::VectorXd k4 = f(t + h, state + h * k3);
    state += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

inline Eigen::VectorXd Specimen::sensors(double t, const Platens &platens) const
{
    const int n = b_.n();
    Eigen::VectorXd p(n), dp(n);
    platens(t, p, dp);
    return sensors_of(deriv(state, p, dp, nullptr));
}

inline Eigen::VectorXd Specimen::platen_forces(double t, const Platens &platens) const
{
    const int n = b_.n();
    Eigen::VectorXd p(n), dp(n), fp(n);
    platens(t, p, dp);
    (void)deriv(state, p, dp, &fp);
    return fp;
}

inline std::vector<bool> Specimen::lifted(double t, const Platens &platens) const
{
    const int n = b_.n(), d = b_.dof();
    Eigen::VectorXd p(n), dp(n);
    platens(t, p, dp);
    std::vector<bool> out(static_cast<size_t>(n), false);
    for (int i = 0; b_.car() && i < n; ++i) {
        const Corner &c = b_.corner[static_cast<size_t>(i)];
        out[static_cast<size_t>(i)] =
            c.tyre_n_m * (p(i) - state(3 + i)) <= -f0_[static_cast<size_t>(i)]; /* as the core */
    }
    (void)d;
    return out;
}

inline std::vector<std::pair<double, double>> Specimen::modes() const
{
    const int n = b_.n(), d = b_.dof();
    Eigen::MatrixXd k = Eigen::MatrixXd::Zero(d, d), c = Eigen::MatrixXd::Zero(d, d);
    for (int i = 0; i < n; ++i) {
        const Corner &cr = b_.corner[static_cast<size_t>(i)];
        Eigen::VectorXd dd = Eigen::VectorXd::Zero(d); // the corner's deflection
        dd.head(3) = -t_.row(i).transpose();
        if (b_.car()) {
            dd(3 + i) = 1;
            k(3 + i, 3 + i) += cr.tyre_n_m;
        }
        k += cr.spring_n_m * dd * dd.transpose();
        c += cr.damper.mean() * dd * dd.transpose();
    }
    // the state matrix without the DOFs the body does not have (roll 0)
    std::vector<int> keep;
    for (int j = 0; j < d; ++j) {
        if (j != 2 || b_.roll_kgm2 > 0) {
            keep.push_back(j);
        }
    }
    const int m = static_cast<int>(keep.size());
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * m, 2 * m);
    for (int r = 0; r < m; ++r) {
        a(r, m + r) = 1;
        for (int s = 0; s < m; ++s) {
            a(m + r, s) = -k(keep[static_cast<size_t>(r)], keep[static_cast<size_t>(s)]) /
                          mass_(keep[static_cast<size_t>(r)]);
            a(m + r, m + s) = -c(keep[static_cast<size_t>(r)], keep[static_cast<size_t>(s)]) /
                              mass_(keep[static_cast<size_t>(r)]);
        }
    }
    const Eigen::VectorXcd lam = a.eigenvalues();
    std::vector<std::pair<double, double>> out;
    for (int j = 0; j < lam.size(); ++j) {
        if (lam(j).imag() > 0) {
            const double w = std::abs(lam(j));
            out.emplace_back(w / (2 * M_PI), -lam(j).real() / w);
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace ref

#endif // REF_SPECIMEN_HPP
