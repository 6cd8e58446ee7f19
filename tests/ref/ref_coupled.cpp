// ref_coupled.cpp - the coupled-specimen reference (ref_specimen.hpp) checked
// on its own, then the fixed-point core's coupled axes (rig_axes_step)
// against it (issue #18, plan18 section 3). The specimens are the shipped
// plant files' (usage: ref_coupled --signals DIR FOUR-POSTER.ini
// TWO-POSTER.ini; ctest passes hil/plants/four-poster.ini, the host's mid-size
// car ilcrig._fourposter.MIDSIZE, and hil/plants/two-poster.ini, the beam),
// read by the reference from the parsed plant file's values in engineering
// units (rig_params_load, rig_params_axis_view), never from the core's
// coefficients; an analytic symmetric beam for the modes.
//
// The specimen alone (platens as functions of time):
//  - four-poster.ini's static tyre loads equal the host's
//    Car.static_tyre_load_n() (its formula on MIDSIZE's values, written here);
//  - the linearised modes equal the host's documented ones (heave 1.21, pitch
//    1.30, roll 1.65, wheel hop 11.6-12.4 Hz; damping 0.30, 0.29, 0.38,
//    0.36-0.39) within 1 %, and the beam's the analytic ones;
//  - RK4 at the reference's step is converged (halving it changes nothing);
//  - energy is conserved without damping (the forces are those of a potential);
//  - driving one platen moves every other corner's remote sensor (by more than
//    1e-3 of the driven one's rms; a held body would give 1e-12, the rounding);
//  - a fast drop of a platen lifts its tyre off, a slow one does not.
//
// The rig, each plant file as a user's rig gets it: the core from
// rig_params_load and rig_params_to_axes (rigsim's path), the reference from
// the same parsed parameters. Linear actuators without oil column only. N axes
// of each axis's VALUES (ref_axis.hpp: the continuous valve eq. 2-4 and
// actuator eq. 5 with the specimen's reaction F on the piston, v' += 1000 F / M
// mm/s^2 as docs/plant-physics.md "External force on the piston"; the PID-FF of
// eq. 1 in double on each axis's own LVDT at the tick, the command held over
// it) and the specimen on the actuators' own x, v, one state integrated by RK4
// at 16 steps per tick (62.5 us at 1 kHz: h/tau = 0.21 for the fastest pole,
// the actuator's 1/tau, well inside RK4's stability limit 2.78; converged: the
// same run at 32 steps differs by at most 2.2e-5 of a signal's rms). The core
// instead takes the exact ZOH of each actuator per substep with the force held,
// and the specimen's leapfrog staggered after it. Sensor noise and quantisation
// off; drive on axis 1 only: a 10 mm 1.5 Hz sine raised over 1 s (10 s), and
// the standard road (DIR/road_<rate>.txt, 20 s). Required: every LVDT fit >=
// 99.99 %, every remote sensor (spindle or beam end acceleration) fit >= 99.9 %
// (fit = 1 - sum e^2 / sum y^2, y the reference), the non-driven corners' rms
// >= 1 % of the driven one's (sine; road 0.1 %: measured 0.53 % at the car's
// other front corner), the maximum errors printed in Q16.16 LSB. Measured at 1
// kHz x 2 substeps (the plants' linear.ini platens): four-poster LVDT fits >=
// 99.9953 %, spindles >= 99.9872 %; two-poster LVDT >= 99.9950 %, beam ends >=
// 99.9993 %. The negative control, on the sine: the reference with the platen
// force's sign flipped must fail both fits (measured worst LVDT -295 / -306 %,
// worst sensor 87.9 / 98.9 %, four- / two-poster). The road on axis 1 alone
// twists the four-poster's platens by up to 27 mm, beyond its limits.warp_mm
// (20): the drive path (rigsim's reader, the target) would refuse or limit it,
// rig_axes_step does not apply the warp, and the model is compared on it as it
// is.
// Exit 0 when every check holds; each failure is printed.
#include "ref_axis.hpp"
#include "ref_specimen.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" {
#include "rig_axes.h"
#include "rig_axes_coeffs.h"
}

// RK4 steps of the coupled reference per tick (checked against twice as many).
#define REF_STEPS_PER_TICK 16u

namespace
{

int failures = 0;

void check(bool ok, const char *what, double got, double want)
{
    std::printf("%-58s %14.9g  (want %.6g)  %s\n", what, got, want, ok ? "ok" : "FAILED");
    if (!ok) {
        ++failures;
    }
}

// ------------------------------------------------------- the plant files

// A coupled plant file as a user's rig loads it (rig_params_load), sensor
// noise and quantisation off (the LVDTs', shared and per axis, and the
// accelerometers'); the core converts p (rig_params_to_axes), the reference
// reads its values per axis (rig_params_axis_view: the shared values with
// that axis's overrides in their place), in engineering units.
struct Plant {
    std::string kind; // the file's name without .ini: "four-poster"
    rig_params_t p;
    std::vector<rig_params_t> axis; // one view per axis
};

Plant load_plant(const char *path)
{
    Plant pl;
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_load(&pl.p, path, err, sizeof err) != 0) {
        std::fprintf(stderr, "%s\n", err);
        std::exit(2);
    }
    pl.kind = path;
    pl.kind = pl.kind.substr(pl.kind.find_last_of('/') + 1);
    pl.kind = pl.kind.substr(0, pl.kind.rfind(".ini"));
    for (rig_param_id_t id :
         { RIG_P_SENSOR_BITS, RIG_P_SENSOR_NOISE, RIG_P_ACC_RES, RIG_P_ACC_NOISE }) {
        pl.p.v[id] = 0;
        for (unsigned a = 0; a < RIG_MAX_AXES; ++a) {
            pl.p.ax_set[a][id] = 0;
        }
    }
    const unsigned n = static_cast<unsigned>(pl.p.v[RIG_P_AXES]);
    if (pl.p.v[RIG_P_BODY_KG] <= 0.0 || n < 2) {
        std::fprintf(stderr, "ref_coupled: %s: not a coupled plant (specimen.body_kg, axes)\n",
                     path);
        std::exit(2);
    }
    for (unsigned a = 0; a < n; ++a) {
        rig_params_t v;
        rig_params_axis_view(&pl.p, a + 1, &v);
        if (v.v[RIG_P_RATED_FLOW] != 0.0 || v.v[RIG_P_OIL_HZ] > 0.0) {
            std::fprintf(stderr,
                         "ref_coupled: %s: axis %u: the coupled reference models the linear "
                         "actuator without oil column only\n",
                         path, a + 1);
            std::exit(2);
        }
        pl.axis.push_back(v);
    }
    return pl;
}

// The plant file's coupled specimen as the reference's Body, SI: the body's
// keys, and each corner's from its axis's view (specimen.*: N/mm and mm/s to
// N/m and m/s).
ref::Body body_of(const Plant &pl)
{
    ref::Body b;
    b.mass_kg = pl.p.v[RIG_P_BODY_KG];
    b.pitch_kgm2 = pl.p.v[RIG_P_PITCH_KGM2];
    b.roll_kgm2 = pl.p.v[RIG_P_ROLL_KGM2];
    for (const rig_params_t &view : pl.axis) {
        const double *v = view.v;
        ref::Corner c;
        c.x_m = v[RIG_P_SPEC_X];
        c.y_m = v[RIG_P_SPEC_Y];
        c.unsprung_kg = v[RIG_P_UNSPRUNG_KG];
        c.spring_n_m = 1000.0 * v[RIG_P_SPEC_SPRING];
        c.tyre_n_m = 1000.0 * v[RIG_P_TYRE_N_MM];
        c.damper.c_comp = v[RIG_P_SPEC_COMP];
        c.damper.c_reb = v[RIG_P_SPEC_REB];
        c.damper.knee_m_s = v[RIG_P_SPEC_KNEE] / 1000.0;
        c.damper.ratio = v[RIG_P_SPEC_KNEE] > 0 ? v[RIG_P_SPEC_RATIO] : 1.0;
        b.corner.push_back(c);
    }
    return b;
}

// The analytic symmetric beam of the modes: two-poster.ini's 400 kg,
// 120 kg m^2, ends at -+1 m and 100 N/mm, one damping rate at each end both
// ways and no knee (the rig's beam, two-poster.ini, has 2 / 3 N/(mm/s) and
// a knee: its modes have no closed form)
ref::Body beam(double damping_n_s_m)
{
    ref::Body b;
    b.mass_kg = 400;
    b.pitch_kgm2 = 120;
    for (double x : { 1.0, -1.0 }) {
        ref::Corner c;
        c.x_m = x;
        c.spring_n_m = 1e5;
        c.damper.c_comp = c.damper.c_reb = damping_n_s_m;
        b.corner.push_back(c);
    }
    return b;
}

double rms(const std::vector<double> &v)
{
    double s = 0;
    for (double x : v) {
        s += x * x;
    }
    return std::sqrt(s / static_cast<double>(v.size()));
}

// Platen 1 moves by f(t), the others are held.
ref::Specimen::Platens one_platen(std::function<double(double)> pos,
                                  std::function<double(double)> vel)
{
    return [pos, vel](double t, Eigen::VectorXd &p, Eigen::VectorXd &dp) {
        p.setZero();
        dp.setZero();
        p(0) = pos(t);
        dp(0) = vel(t);
    };
}

// Sensor histories of a run of `seconds` at step h, sampled every `every` steps.
std::vector<std::vector<double>> run(ref::Specimen &s, const ref::Specimen::Platens &pl,
                                     double seconds, double h, int every)
{
    std::vector<std::vector<double>> out(static_cast<size_t>(s.body().n()));
    const long steps = std::lround(seconds / h);
    for (long k = 0; k < steps; ++k) {
        s.step(static_cast<double>(k) * h, h, pl);
        if ((k + 1) % every == 0) {
            const Eigen::VectorXd a = s.sensors(static_cast<double>(k + 1) * h, pl);
            for (int i = 0; i < a.size(); ++i) {
                out[static_cast<size_t>(i)].push_back(a(i));
            }
        }
    }
    return out;
}

// car: four-poster.ini's body (the host's MIDSIZE)
void statics_and_modes(const ref::Body &car)
{
    const std::vector<double> f0 = ref::static_tyre_loads(car);
    // the host's formula: sprung share by axle (b, b, a, a) / (2 (a + b)) plus the wheel
    const double host_front = (1500.0 * 1.45 / (2 * 2.70) + 40) * ref::GRAVITY_M_S2;
    const double host_rear = (1500.0 * 1.25 / (2 * 2.70) + 36) * ref::GRAVITY_M_S2;
    check(std::fabs(f0[0] - host_front) < 0.01 && std::fabs(f0[1] - host_front) < 0.01,
          "car: static tyre load front, N", f0[0], host_front);
    check(std::fabs(f0[2] - host_rear) < 0.01 && std::fabs(f0[3] - host_rear) < 0.01,
          "car: static tyre load rear, N", f0[2], host_rear);

    const auto m = ref::Specimen(car).modes();
    check(m.size() == 7, "car: oscillating modes", static_cast<double>(m.size()), 7);
    if (m.size() == 7) {
        const char *name[3] = { "heave", "pitch", "roll" };
        const double f_doc[3] = { 1.21, 1.30, 1.65 }, z_doc[3] = { 0.30, 0.29, 0.38 };
        char what[80];
        for (int j = 0; j < 3; ++j) {
            std::snprintf(what, sizeof what, "car: %s frequency, Hz", name[j]);
            check(std::fabs(m[static_cast<size_t>(j)].first / f_doc[j] - 1) < 0.01, what,
                  m[static_cast<size_t>(j)].first, f_doc[j]);
            std::snprintf(what, sizeof what, "car: %s damping ratio", name[j]);
            check(std::fabs(m[static_cast<size_t>(j)].second - z_doc[j]) < 0.01, what,
                  m[static_cast<size_t>(j)].second, z_doc[j]);
        }
        for (size_t j = 3; j < 7; ++j) {
            check(m[j].first > 11.6 * 0.99 && m[j].first < 12.4 * 1.01,
                  "car: wheel hop frequency (11.6-12.4), Hz", m[j].first, 12.0);
            check(m[j].second > 0.36 - 0.01 && m[j].second < 0.39 + 0.01,
                  "car: wheel hop damping ratio (0.36-0.39)", m[j].second, 0.375);
        }
    }

    const auto mb = ref::Specimen(beam(2000)).modes();
    const double wh = std::sqrt(2e5 / 400), wp = std::sqrt(2e5 / 120);
    check(mb.size() == 2, "beam: oscillating modes", static_cast<double>(mb.size()), 2);
    if (mb.size() == 2) {
        check(std::fabs(mb[0].first - wh / (2 * M_PI)) < 1e-9, "beam: heave sqrt(2k/m), Hz",
              mb[0].first, wh / (2 * M_PI));
        check(std::fabs(mb[0].second - 4000 / (2 * std::sqrt(2e5 * 400))) < 1e-9,
              "beam: heave damping 2c/(2 sqrt(2k m))", mb[0].second,
              4000 / (2 * std::sqrt(2e5 * 400)));
        check(std::fabs(mb[1].first - wp / (2 * M_PI)) < 1e-9, "beam: pitch sqrt(2k x^2/I), Hz",
              mb[1].first, wp / (2 * M_PI));
    }
}

void dynamics(const ref::Body &midsize)
{
    const double h = 1e-3 / 16; // the reference's step at 1 kHz: 16 per tick
    const double two_pi = 2 * M_PI;
    // a 5 mm sum of sines at the body modes (0.7-2.9 Hz) on platen 1 only: at
    // the wheel hop the driven spindle moves alone (its accelerations grow as
    // f^2 while the body filters them out)
    auto pos = [two_pi](double t) {
        double p = 0;
        for (double f : { 0.7, 1.1, 1.3, 1.7, 2.3, 2.9 }) {
            p += 0.005 / 3 * std::sin(two_pi * f * t + f);
        }
        return p;
    };
    auto vel = [two_pi](double t) {
        double v = 0;
        for (double f : { 0.7, 1.1, 1.3, 1.7, 2.3, 2.9 }) {
            v += 0.005 / 3 * two_pi * f * std::cos(two_pi * f * t + f);
        }
        return v;
    };
    const auto pl = one_platen(pos, vel);
    for (const ref::Body &body : { midsize, beam(2000) }) {
        const char *kind = body.car() ? "car" : "beam";
        ref::Specimen fine(body), finer(body);
        const auto a = run(fine, pl, 4.0, h, 16);
        const auto b = run(finer, pl, 4.0, h / 2, 32);
        double worst = 0;
        for (size_t i = 0; i < a.size(); ++i) {
            double e = 0;
            for (size_t k = 0; k < a[i].size(); ++k) {
                e = std::max(e, std::fabs(a[i][k] - b[i][k]));
            }
            worst = std::max(worst, e / rms(a[i]));
        }
        char what[80];
        std::snprintf(what, sizeof what, "%s: RK4 at h vs h/2, max |e| / rms", kind);
        check(worst < 1e-5, what, worst, 1e-5); /* the damper's kink at v = 0 */
        for (size_t i = 1; i < a.size(); ++i) {
            std::snprintf(what, sizeof what, "%s: corner %zu sensor rms / corner 1's", kind, i + 1);
            check(rms(a[i]) >= 1e-3 * rms(a[0]), what, rms(a[i]) / rms(a[0]),
                  1e-3); /* noise: 1e-12 */
        }
    }

    // without damping, kinetic + spring energy stays (the linear region: 2 mm)
    ref::Body car = midsize;
    for (auto &c : car.corner) {
        c.damper.c_comp = c.damper.c_reb = 0;
    }
    ref::Specimen s(car);
    s.state(0) = 0.002;
    s.state(1) = 0.001;
    s.state(2) = -0.001;
    const auto held = one_platen([](double) { return 0.0; }, [](double) { return 0.0; });
    auto energy = [&car](const Eigen::VectorXd &st) {
        const int d = car.dof();
        double e = 0.5 * (car.mass_kg * st(d) * st(d) + car.pitch_kgm2 * st(d + 1) * st(d + 1) +
                          car.roll_kgm2 * st(d + 2) * st(d + 2));
        for (int i = 0; i < 4; ++i) {
            const ref::Corner &c = car.corner[static_cast<size_t>(i)];
            const double zb = st(0) + c.x_m * st(1) + c.y_m * st(2);
            e += 0.5 * c.unsprung_kg * st(d + 3 + i) * st(d + 3 + i);
            e += 0.5 * c.spring_n_m * (st(3 + i) - zb) * (st(3 + i) - zb);
            e += 0.5 * c.tyre_n_m * st(3 + i) * st(3 + i);
        }
        return e;
    };
    const double e0 = energy(s.state);
    double drift = 0;
    for (long k = 0; k < 80000; ++k) {
        s.step(static_cast<double>(k) * h, h, held);
        drift = std::max(drift, std::fabs(energy(s.state) / e0 - 1));
    }
    check(drift < 1e-10, "car, no damping: energy drift over 5 s", drift, 1e-10);

    // a 40 mm drop of platen 1, a half-cosine over 20 ms (about 100 m/s^2
    // peak: more than g plus the suspension can give the wheel) lifts it off;
    // over 400 ms (0.25 m/s^2 peak) it does not
    for (double dur : { 0.020, 0.400 }) {
        auto dp = [dur](double t) {
            return t < dur ? -0.020 * (1 - std::cos(M_PI * t / dur)) : -0.040;
        };
        auto dv = [dur](double t) {
            return t < dur ? -0.020 * M_PI / dur * std::sin(M_PI * t / dur) : 0.0;
        };
        const auto pd = one_platen(dp, dv);
        ref::Specimen sd(midsize);
        long lifted = 0, other = 0;
        for (long k = 0; k < 16000; ++k) {
            sd.step(static_cast<double>(k) * h, h, pd);
            const auto l = sd.lifted(static_cast<double>(k + 1) * h, pd);
            lifted += l[0] ? 1 : 0;
            other += (l[1] || l[2] || l[3]) ? 1 : 0;
        }
        const double ms = static_cast<double>(lifted) * h * 1e3;
        if (dur < 0.1) {
            /* the platen falls away faster than g plus the spring can follow
             * for the whole 20 ms half-cosine, and the wheel lands at its end */
            check(ms > 15 && ms < 25, "car: 40 mm drop in 20 ms, corner 1 off the platen, ms", ms,
                  20);
        } else {
            check(ms == 0, "car: 40 mm drop in 400 ms, corner 1 off the platen, ms", ms, 0);
        }
        check(other == 0, "car: the other corners stay on their platens, steps",
              static_cast<double>(other), 0);
    }
}

// The N-axis rig in double: N linear axes (ref_axis.hpp's continuous valve
// and eq. 5 actuator, plus the platen force F_i of the specimen on axis i's
// piston) and the specimen (ref_specimen.hpp), one state vector integrated by
// classical RK4 at `per_tick` steps per tick; the platens the body sees are
// the actuators' own x, v (mm, mm/s -> m, m/s), the force on the piston is
// the body's reaction (N, +x). The PID-FF of eq. 1 per axis at the tick on
// its own LVDT (x, noise off), its command held over the tick. Records each
// axis's LVDT and each corner's remote sensor at the end of every tick.
struct Rig {
    std::vector<ref_axis::Model> ax;
    std::vector<ref_axis::Pid> pid;
    ref::Specimen spec;
    unsigned per_tick;
    double force_sign; // +1; -1 the deliberately wrong reference
    Eigen::VectorXd s; // axis states (6 each), then the specimen's

    // Axis a from the plant's view of it; its specimen.* keys are the
    // corner's (the body's), so the actuator has no specimen of its own.
    Rig(const Plant &pl, const ref::Body &b, unsigned steps, double sign)
        : spec(b), per_tick(steps), force_sign(sign)
    {
        for (rig_params_t view : pl.axis) {
            view.v[RIG_P_SPEC_COMP] = view.v[RIG_P_SPEC_REB] = view.v[RIG_P_SPEC_KNEE] = 0.0;
            ax.push_back(ref_axis::build(view));
            pid.emplace_back(view, ax.back().vmax);
        }
        s = Eigen::VectorXd::Zero(ref_axis::N * b.n() + spec.state.size());
    }

    Eigen::VectorXd deriv(const Eigen::VectorXd &x, const std::vector<double> &u,
                          Eigen::VectorXd *sensors) const
    {
        const int n = static_cast<int>(ax.size()), na = ref_axis::N * n;
        Eigen::VectorXd p(n), dp(n), fp(n), d(x.size());
        for (int a = 0; a < n; ++a) {
            p(a) = x(ref_axis::N * a + 3) / 1000.0;
            dp(a) = x(ref_axis::N * a + 2) / 1000.0;
        }
        d.tail(x.size() - na) = spec.deriv(x.tail(x.size() - na), p, dp, &fp);
        for (int a = 0; a < n; ++a) {
            const ref_axis::Vec z = x.segment<ref_axis::N>(ref_axis::N * a);
            d.segment<ref_axis::N>(ref_axis::N * a) = ref_axis::deriv_ext(
                ax[static_cast<size_t>(a)], z, u[static_cast<size_t>(a)], force_sign * fp(a));
        }
        if (sensors != nullptr) {
            *sensors = spec.sensors_of(d.tail(x.size() - na));
        }
        return d;
    }

    // the spool limit and end stops as ref_axis::reference, after each step
    void limits()
    {
        for (size_t a = 0; a < ax.size(); ++a) {
            const ref_axis::Model &m = ax[a];
            auto z = s.segment<ref_axis::N>(ref_axis::N * static_cast<int>(a));
            ref_axis::spool_limit(m, z);
            if (m.stops && std::fabs(z(3)) >= m.half) {
                z(3) = std::copysign(m.half, z(3));
                z(2) = z(3) > 0 ? std::fmin(z(2), 0.0) : std::fmax(z(2), 0.0);
            }
        }
    }

    // one tick from the references r (mm); returns LVDTs (mm) and sensors (m/s^2)
    void tick(const std::vector<double> &r, std::vector<double> &lvdt, Eigen::VectorXd &acc)
    {
        const size_t n = ax.size();
        std::vector<double> u(n);
        for (size_t a = 0; a < n; ++a) {
            u[a] = pid[a].step(r[a], s(ref_axis::N * static_cast<int>(a) + 3));
        }
        const double h = 1.0 / (ax[0].rate * per_tick);
        for (unsigned k = 0; k < per_tick; ++k) {
            const Eigen::VectorXd k1 = deriv(s, u, nullptr);
            const Eigen::VectorXd k2 = deriv(s + h / 2 * k1, u, nullptr);
            const Eigen::VectorXd k3 = deriv(s + h / 2 * k2, u, nullptr);
            const Eigen::VectorXd k4 = deriv(s + h * k3, u, nullptr);
            s += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
            limits();
        }
        (void)deriv(s, u, &acc);
        lvdt.resize(n);
        for (size_t a = 0; a < n; ++a) {
            lvdt[a] = s(ref_axis::N * static_cast<int>(a) + 3);
        }
    }
};

struct Series {
    std::vector<std::vector<double>> lvdt, acc; // [axis][tick]
};

// The reference on the drive r (mm, on axis 1; the others 0) at per_tick RK4
// steps, the platen force times force_sign.
Series run_reference(const Plant &pl, const ref::Body &b, const std::vector<double> &r,
                     unsigned per_tick, double force_sign = 1.0)
{
    Rig rig(pl, b, per_tick, force_sign);
    const size_t n = static_cast<size_t>(b.n());
    Series out{ std::vector<std::vector<double>>(n), std::vector<std::vector<double>>(n) };
    std::vector<double> ref(n, 0.0), lvdt;
    Eigen::VectorXd acc;
    for (double x : r) {
        ref[0] = x;
        rig.tick(ref, lvdt, acc);
        for (size_t a = 0; a < n; ++a) {
            out.lvdt[a].push_back(lvdt[a]);
            out.acc[a].push_back(acc(static_cast<int>(a)));
        }
    }
    return out;
}

// The core (rig_axes_step) on the same drive: the plant file's axes and
// coupled specimen through the start-up conversion of a user's rig
// (rig_params_to_axes, as rigsim's).
Series run_core(const Plant &pl, const std::vector<int32_t> &rq)
{
    static rig_axes_coeffs_t c;
    static rig_axes_t m;
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_to_axes(&pl.p, &c, err, sizeof err) != 0) {
        std::fprintf(stderr, "%s\n", err);
        std::exit(2);
    }
    if (c.coupled == 0 || c.n != pl.axis.size()) {
        std::fprintf(stderr, "ref_coupled: %s: %u axes, coupled %u after the conversion\n",
                     pl.kind.c_str(), c.n, c.coupled);
        std::exit(2);
    }
    rig_axes_init(&m, &c);
    const size_t n = c.n;
    Series out{ std::vector<std::vector<double>>(n), std::vector<std::vector<double>>(n) };
    int32_t ref[RIG_MAX_AXES] = { 0 };
    for (size_t k = 0; k < rq.size(); ++k) {
        rig_axes_out_t o;
        ref[0] = rq[k];
        rig_axes_step(&m, static_cast<uint32_t>(k), ref, &o);
        for (size_t a = 0; a < n; ++a) {
            out.lvdt[a].push_back(o.axis[a].pos_mm_q16 / 65536.0);
            out.acc[a].push_back(o.accel_q16[a] / 65536.0);
        }
    }
    return out;
}

// fit = 1 - sum e^2 / sum y^2 (%, as ref_vs_core), and max |e|
std::pair<double, double> fit(const std::vector<double> &core, const std::vector<double> &ref)
{
    double se = 0, sr = 0, maxe = 0;
    for (size_t i = 0; i < ref.size(); ++i) {
        const double e = core[i] - ref[i];
        se += e * e;
        sr += ref[i] * ref[i];
        maxe = std::max(maxe, std::fabs(e));
    }
    return { 100.0 * (1.0 - se / sr), maxe };
}

// The fits required of the core against the reference.
constexpr double LVDT_FIT_MIN = 99.99, SENSOR_FIT_MIN = 99.9;

// The worst LVDT and remote-sensor fits (%) of core against ref.
std::pair<double, double> worst_fits(const Series &core, const Series &ref)
{
    double lvdt = 100, acc = 100;
    for (size_t a = 0; a < ref.lvdt.size(); ++a) {
        lvdt = std::min(lvdt, fit(core.lvdt[a], ref.lvdt[a]).first);
        acc = std::min(acc, fit(core.acc[a], ref.acc[a]).first);
    }
    return { lvdt, acc };
}

// The core against the reference on the drive r (mm) on axis 1; with
// `control`, also against the deliberately wrong reference (the platen force's
// sign flipped), which must fail the fits.
void core_vs_reference(const Plant &pl, const char *drive, const std::vector<double> &r,
                       bool control)
{
    const char *kind = pl.kind.c_str();
    std::vector<int32_t> rq(r.size());
    std::vector<double> rr(r.size());
    for (size_t i = 0; i < r.size(); ++i) { // both see the same quantised reference
        rq[i] = static_cast<int32_t>(std::lrint(r[i] * 65536.0));
        rr[i] = rq[i] / 65536.0;
    }
    const ref::Body body = body_of(pl);
    const Series ref = run_reference(pl, body, rr, REF_STEPS_PER_TICK);
    const Series core = run_core(pl, rq);
    char what[120];
    // RK4 converged: the same run at twice the steps
    const Series fine = run_reference(pl, body, rr, 2 * REF_STEPS_PER_TICK);
    double conv = 0;
    for (size_t a = 0; a < ref.acc.size(); ++a) {
        const auto f = fit(ref.acc[a], fine.acc[a]);
        conv = std::max(conv, f.second / rms(fine.acc[a]));
        const auto g = fit(ref.lvdt[a], fine.lvdt[a]);
        conv = std::max(conv, g.second / rms(fine.lvdt[a]));
    }
    // 1e-4 of the rms bounds the reference's own share of any fit below
    // 1e-6 % (measured 1.7e-7 .. 2.2e-5: RK4 is 4th order in the smooth
    // parts, the damper's slope change at v = 0 and the knee limit it)
    std::snprintf(what, sizeof what, "%s %s: reference RK4 h vs h/2, max |e| / rms", kind, drive);
    check(conv < 1e-4, what, conv, 1e-4);
    for (size_t a = 0; a < ref.lvdt.size(); ++a) {
        const auto f = fit(core.lvdt[a], ref.lvdt[a]);
        std::snprintf(what, sizeof what, "%s %s: axis %zu LVDT fit %%, max err %.0f LSB", kind,
                      drive, a + 1, f.second * 65536.0);
        check(f.first >= LVDT_FIT_MIN, what, f.first, LVDT_FIT_MIN);
    }
    for (size_t a = 0; a < ref.acc.size(); ++a) {
        const auto f = fit(core.acc[a], ref.acc[a]);
        std::snprintf(what, sizeof what, "%s %s: corner %zu sensor fit %%, max err %.0f LSB", kind,
                      drive, a + 1, f.second * 65536.0);
        check(f.first >= SENSOR_FIT_MIN, what, f.first, SENSOR_FIT_MIN);
    }
    // coupled through the body: 1 % of the driven corner's rms on the sine;
    // the road's 0.5-100 Hz content shakes the driven wheel at its hop (12
    // Hz) alone, and the front-right spindle of the car measures 0.53 % of
    // the driven one's, so 0.1 % there (a held body would give 0)
    const double least = std::string(drive) == "road" ? 0.001 : 0.01;
    for (size_t a = 1; a < ref.acc.size(); ++a) {
        std::snprintf(what, sizeof what, "%s %s: corner %zu sensor rms / corner 1's (core)", kind,
                      drive, a + 1);
        const double q = rms(core.acc[a]) / rms(core.acc[0]);
        check(q >= least, what, q, least);
    }
    if (control) {
        const auto w = worst_fits(core, run_reference(pl, body, rr, REF_STEPS_PER_TICK, -1.0));
        std::snprintf(what, sizeof what, "%s %s: wrong ref (sign -1): worst LVDT fit %% below",
                      kind, drive);
        check(w.first < LVDT_FIT_MIN, what, w.first, LVDT_FIT_MIN);
        std::snprintf(what, sizeof what, "%s %s: wrong ref (sign -1): worst sensor fit %% below",
                      kind, drive);
        check(w.second < SENSOR_FIT_MIN, what, w.second, SENSOR_FIT_MIN);
    }
}

// 10 mm at 1.5 Hz, raised from rest over its first second, 10 s at the rate
std::vector<double> raised_sine(double rate)
{
    std::vector<double> r(static_cast<size_t>(10.0 * rate));
    for (size_t k = 0; k < r.size(); ++k) {
        const double t = static_cast<double>(k) / rate;
        const double env = (t < 1.0) ? 0.5 * (1.0 - std::cos(M_PI * t)) : 1.0;
        r[k] = 10.0 * env * std::sin(2.0 * M_PI * 1.5 * t);
    }
    return r;
}

void against_the_core(const Plant &pl, const std::string &signals)
{
    const double rate = pl.p.v[RIG_P_RATE_HZ];
    const std::string road = signals + "/road_" + std::to_string(std::lrint(rate)) + ".txt";
    core_vs_reference(pl, "sine", raised_sine(rate), true);
    core_vs_reference(pl, "road", ref_axis::read_signal(road), false);
}

} // namespace

int main(int argc, char **argv)
{
    if (argc != 5 || std::string(argv[1]) != "--signals") {
        std::fprintf(stderr, "usage: ref_coupled --signals DIR FOUR-POSTER.ini TWO-POSTER.ini\n");
        return 2;
    }
    const Plant four = load_plant(argv[3]), two = load_plant(argv[4]);
    const ref::Body car = body_of(four);
    if (!(car.n() == 4 && car.car()) || body_of(two).n() != 2) {
        std::fprintf(stderr, "ref_coupled: %s: a car on 4 axes, %s: a specimen on 2 axes\n",
                     argv[3], argv[4]);
        return 2;
    }
    statics_and_modes(car);
    dynamics(car);
    against_the_core(four, argv[2]);
    against_the_core(two, argv[2]);
    std::printf("%s\n", failures == 0 ? "ref_coupled: every check holds" : "ref_coupled: FAILED");
    return failures == 0 ? 0 : 1;
}
