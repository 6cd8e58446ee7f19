// ref_coupled.cpp - checks of the coupled-specimen reference (ref_specimen.hpp)
// before the fixed-point core is compared with it (issue #18): on the host's
// mid-size car (ilcrig._fourposter.MIDSIZE, its values copied here with their
// source) and a two-poster beam.
//
//  - static tyre loads equal the host's Car.static_tyre_load_n();
//  - the linearised modes equal the host's documented ones (heave 1.21, pitch
//    1.30, roll 1.65, wheel hop 11.6-12.4 Hz; damping 0.30, 0.29, 0.38,
//    0.36-0.39) within 1 %, and the beam's the analytic ones;
//  - RK4 at the reference's step is converged (halving it changes nothing);
//  - energy is conserved without damping (the forces are those of a potential);
//  - driving one platen moves every other corner's remote sensor (by more than
//    1e-3 of the driven one's rms; a held body would give 1e-12, the rounding);
//  - a fast drop of a platen lifts its tyre off, a slow one does not.
// Exit 0 when every check holds; each failure is printed.
#include "ref_specimen.hpp"

#include <cstdio>

namespace
{

int failures = 0;

void check(bool ok, const char *what, double got, double want)
{
    std::printf("%-58s %12.6g  (want %.6g)  %s\n", what, got, want, ok ? "ok" : "FAILED");
    if (!ok) {
        ++failures;
    }
}

// ilcrig._fourposter.MIDSIZE (host/src/ilcrig/_fourposter.py, class Car)
ref::Body midsize()
{
    const double a = 1.25, b = 1.45, t = 1.55;
    ref::Body car;
    car.mass_kg = 1500.0;
    car.pitch_kgm2 = 1500.0 * a * b;
    car.roll_kgm2 = 1500.0 * 0.6 * 0.6;
    const double x[4] = { a, a, -b, -b }, y[4] = { t / 2, -t / 2, t / 2, -t / 2 };
    const double mu[4] = { 40, 40, 36, 36 }, cc[4] = { 1200, 1200, 1000, 1000 };
    const double cr[4] = { 3200, 3200, 3000, 3000 };
    for (int i = 0; i < 4; ++i) {
        ref::Corner c;
        c.x_m = x[i];
        c.y_m = y[i];
        c.unsprung_kg = mu[i];
        c.spring_n_m = 25e3;
        c.tyre_n_m = 200e3;
        c.damper.c_comp = cc[i];
        c.damper.c_reb = cr[i];
        car.corner.push_back(c);
    }
    return car;
}

// the two-poster of plan18 (hil/plants/two-poster.ini to come): 400 kg,
// 120 kg m^2, ends at -+1 m, 100 N/mm and 2 N/(mm/s) at each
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

void statics_and_modes()
{
    const ref::Body car = midsize();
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

void dynamics()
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
    for (const ref::Body &body : { midsize(), beam(2000) }) {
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
    ref::Body car = midsize();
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
    check(drift < 1e-7, "car, no damping: energy drift over 5 s", drift, 1e-7);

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
        ref::Specimen sd(midsize());
        long lifted = 0, other = 0;
        for (long k = 0; k < 16000; ++k) {
            sd.step(static_cast<double>(k) * h, h, pd);
            const auto l = sd.lifted(static_cast<double>(k + 1) * h, pd);
            lifted += l[0] ? 1 : 0;
            other += (l[1] || l[2] || l[3]) ? 1 : 0;
        }
        const double ms = static_cast<double>(lifted) * h * 1e3;
        if (dur < 0.1) {
            check(ms > 1 && ms < 200, "car: 40 mm drop in 20 ms, corner 1 off the platen, ms", ms,
                  10);
        } else {
            check(ms == 0, "car: 40 mm drop in 400 ms, corner 1 off the platen, ms", ms, 0);
        }
        check(other == 0, "car: the other corners stay on their platens, steps",
              static_cast<double>(other), 0);
    }
}

} // namespace

int main()
{
    statics_and_modes();
    dynamics();
    std::printf("%s\n", failures == 0 ? "ref_coupled: every check holds" : "ref_coupled: FAILED");
    return failures == 0 ? 0 : 1;
}
