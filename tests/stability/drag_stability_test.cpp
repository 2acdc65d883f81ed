// Stability of the drag laws at the extremes: particle Reynolds numbers from
// 1e-8 to 1e4 and void fractions from the random close packing (~0.36) to 1, for every law
// gas.drag offers; and the Ergun/Wen-Yu switch at eps = 0.8 with and without the smoothing blend
// (gas.drag: gidaspow_blended, Huilin & Gidaspow 2003). The references are the published
// correlations written out here as printed (with Cd and 1/Re, not the code's expanded forms;
// sources: docs/references.md), so a wrong formula in cfd-node/physics/drag.cpp cannot agree with
// itself.
//
// Pass: beta finite and positive everywhere; equal to the printed correlation; continuous in Re
// and eps but for the published jumps (the eps = 0.8 switch and Schiller-Naumann's Re = 1000
// switch), which are asserted to be exactly the published ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "cfd-node/physics/drag.hpp"

namespace granair::cfd {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRho = 1.2, kMu = 1.8e-5, kD = 1e-3;  // air, a 1 mm particle

// Round-off: the code and the references below evaluate the same closed forms in another order
// (e.g. 24/Re * slip against 24 mu/(eps rho d)), a dozen roundings of 1.1e-16 each; a factor
// pow(eps, -2.65) or pow(eps, 2 - chi) of an argument near 1 adds a few more. 1e-12 relative
// covers that with margin; a wrong coefficient or exponent changes beta by 1e-3 or more.
constexpr double kRoundOff = 1e-12;

DragInput at_reynolds(double eps, double re) {
    DragInput in;
    in.eps = eps;
    in.d = kD;
    in.rho_f = kRho;
    in.mu_f = kMu;
    in.slip = re * kMu / (eps * kRho * kD);  // eq. (10) solved for the slip
    return in;
}

// ---- The correlations as printed -----------------------------------------------------------

double ref_re(const DragInput& in) {
    return in.slip * in.eps * in.rho_f * in.d / in.mu_f;
}
double ref_ergun(const DragInput& in) {  // Ergun (1952), eq. (8) first line
    const double s = 1 - in.eps;
    return 150 * s * s / in.eps * in.mu_f / (in.d * in.d) + 1.75 * s * in.rho_f / in.d * in.slip;
}
double ref_wen_yu(const DragInput& in) {  // Wen & Yu (1966) with Schiller-Naumann (1933) Cd
    const double re = ref_re(in);
    const double cd = re <= 1000 ? 24 / re * (1 + 0.15 * std::pow(re, 0.687)) : 0.44;
    return 0.75 * cd * in.eps * (1 - in.eps) / in.d * in.rho_f * in.slip * std::pow(in.eps, -2.65);
}
double ref_di_felice(const DragInput& in) {  // Di Felice (1994)
    const double re = ref_re(in);
    const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2);
    const double lg = 1.5 - std::log10(re);
    const double chi = 3.7 - 0.65 * std::exp(-lg * lg / 2);
    return 0.75 * cd * in.rho_f * in.slip * std::pow(in.eps, 2 - chi) * (1 - in.eps) / in.d;
}
// Huilin & Gidaspow (2003): phi = 1/2 + arctan(262.5 (eps - 0.8)) / pi.
double ref_phi(double eps) {
    return 0.5 + std::atan(262.5 * (eps - 0.8)) / kPi;
}
double reference(DragLaw law, const DragInput& in) {
    switch (law) {
        case DragLaw::gidaspow:
            return in.eps <= 0.8 ? ref_ergun(in) : ref_wen_yu(in);
        case DragLaw::di_felice:
            return ref_di_felice(in);
        case DragLaw::gidaspow_blended:
            return (1 - ref_phi(in.eps)) * ref_ergun(in) + ref_phi(in.eps) * ref_wen_yu(in);
    }
    return NAN;
}

const DragLaw kLaws[] = {DragLaw::gidaspow, DragLaw::di_felice, DragLaw::gidaspow_blended};
// From the random close packing of spheres (0.36, Scott & Kilgour 1969) to a lone particle.
const double kVoidFractions[] = {0.36, 0.45, 0.6, 0.79, 0.8, 0.81, 0.9, 0.99, 0.999999};

// Re from 1e-8 to 1e4 in steps of a factor 10^(1/100) (2.33 %).
std::vector<double> reynolds_numbers() {
    std::vector<double> re;
    for (int k = -800; k <= 400; ++k)
        re.push_back(std::pow(10.0, k / 100.0));
    return re;
}

// A jump of Schiller-Naumann's Cd at Re = 1000 (0.44 against 24/1000 (1 + 0.15 1000^0.687)) lies
// between the samples k and k+1 that straddle it, for the laws with Wen-Yu at that eps.
// A sample at Re = 1000 itself may land on either branch once the slip is rounded (eq. 10 and
// back), so both intervals next to it are taken as straddling.
bool straddles_re_1000(double re_lo, double re_hi) {
    return re_lo <= 1000 * (1 + 1e-9) && re_hi >= 1000 * (1 - 1e-9);
}
bool has_wen_yu(DragLaw law, double eps) {
    return law == DragLaw::gidaspow_blended || (law == DragLaw::gidaspow && eps > 0.8);
}

TEST(DragStability, BetaIsFinitePositiveAndThePrintedLawFromReOneEMinus8To1E4) {
    for (DragLaw law : kLaws)
        for (double eps : kVoidFractions)
            for (double re : reynolds_numbers()) {
                const DragInput in = at_reynolds(eps, re);
                const double beta = drag_beta(law, in);
                ASSERT_TRUE(std::isfinite(beta) && beta > 0)
                    << core::option_name(law) << " eps " << eps << " Re " << re << ": " << beta;
                const double want = reference(law, in);
                ASSERT_NEAR(beta, want, kRoundOff * want)
                    << core::option_name(law) << " eps " << eps << " Re " << re;
                // The per-particle coefficient gamma = beta V_s / (1 - eps) (eq. 7) is finite as
                // eps -> 1: a lone particle's drag.
                const double gamma = particle_drag_coefficient(law, in);
                ASSERT_TRUE(std::isfinite(gamma) && gamma > 0) << core::option_name(law);
            }
}

TEST(DragStability, BetaIsContinuousInReButForSchillerNaumannsPublishedJumpAtOneThousand) {
    // Continuity bound. Each law's beta is a smooth function of Re whose logarithmic slope
    // d ln beta / d ln Re is at most 1 (beta grows at most linearly with the slip: the inertial
    // terms) plus, for Di Felice, |ln eps| max|d chi / d ln Re| = 1.022 x 0.65 x 0.6065 / ln 10 =
    // 0.175 (from the chi of eq. 'chi' at its steepest, x exp(-x^2/2) <= exp(-1/2)). So between
    // samples a factor q = 10^(1/100) apart, |ln(beta_hi / beta_lo)| <= 1.175 ln q. A jump (a
    // switch, a branch with a wrong constant) of more than ~2.7 % breaks it.
    const std::vector<double> re = reynolds_numbers();
    const double bound = 1.175 * std::log(re[1] / re[0]);
    for (DragLaw law : kLaws)
        for (double eps : kVoidFractions)
            for (std::size_t k = 0; k + 1 < re.size(); ++k) {
                if (has_wen_yu(law, eps) && straddles_re_1000(re[k], re[k + 1])) continue;
                const double lo = drag_beta(law, at_reynolds(eps, re[k]));
                const double hi = drag_beta(law, at_reynolds(eps, re[k + 1]));
                ASSERT_LE(std::abs(std::log(hi / lo)), bound)
                    << core::option_name(law) << " eps " << eps << " Re " << re[k];
            }
    // The one jump: the Cd of Wen-Yu goes from 24/Re (1 + 0.15 Re^0.687) to 0.44 at Re = 1000
    // (eq. 9): beta above / below = 0.44 / Cd(1000) = 1.00800 (Cd(1000) = 0.436501), at any eps
    // above the switch. Sampled at Re = 1000 (1 -+ 1e-12), clear of the rounding of Re: the
    // smooth change over those 2e-12 (slope <= 1) and the round-off stay below 1e-11.
    const double cd_1000 = 24.0 / 1000 * (1 + 0.15 * std::pow(1000.0, 0.687));
    const double jump = drag_beta(DragLaw::gidaspow, at_reynolds(0.9, 1000 * (1 + 1e-12))) /
                        drag_beta(DragLaw::gidaspow, at_reynolds(0.9, 1000 * (1 - 1e-12)));
    EXPECT_NEAR(jump, 0.44 / cd_1000, 1e-11);
}

TEST(DragStability, BetaIsFiniteAndContinuousInTheVoidFractionFromPackingToOne) {
    // From eps = 0.36 to 1 - 1e-6 in steps of 1e-5: every law finite and positive; the smooth
    // laws (di_felice, gidaspow_blended) continuous. Bound on the relative change per step:
    // |d ln beta / d eps| is at most 2 / (1 - eps) + 1 / eps + 3.7 / eps (the factors
    // (1 - eps)^2 / eps of Ergun, eps^-2.65 of Wen-Yu, eps^(2 - chi) of Di Felice; < 12 for
    // 0.36 <= eps <= 0.8, < 210 up to 0.99) plus, for the blend, phi' |W - E| / min(W, E) with
    // phi' <= 262.5 / pi = 83.6 and |W - E| / min(W, E) <= 3.2 for eps in [0.75, 0.85] and
    // Re <= 1e4 (Ergun / Wen-Yu at eps = 0.8: 1.153 at Re 1e-8, 1.061 at 1, 1.733 at 100, 3.676
    // at 1e4; computed with python from the printed laws): 268 more near 0.8. Times the step
    // 1e-5: < 2.1e-3 below eps = 0.99, and < 2.8e-3 at the switch; we assert 5e-3. Above 0.99
    // the step shrinks to keep (1 - eps) / step >= 10: 2 / 10 + 5e-5 < 0.21; we assert 0.25.
    // The published gidaspow switch (a ratio of 1.06 to 3.7) fails the 5e-3 bound; the sweep
    // checks that it jumps by exactly the printed laws' ratio there.
    for (double re : {1e-8, 1e-2, 1.0, 100.0, 1e4})
        for (DragLaw law : kLaws) {
            double eps = 0.36;
            double last = drag_beta(law, at_reynolds(eps, re));
            double worst_away_from_one = 0;
            while (eps < 1 - 1e-6) {
                const double before = eps;
                const double step = std::min(1e-5, (1 - eps) / 10);
                eps = std::min(eps + step, 1 - 1e-6);
                const double beta = drag_beta(law, at_reynolds(eps, re));
                ASSERT_TRUE(std::isfinite(beta) && beta > 0)
                    << core::option_name(law) << " eps " << eps << " Re " << re;
                const double change = std::abs(beta / last - 1);
                if (law == DragLaw::gidaspow && eps > 0.8 && before <= 0.8) {
                    // The switch: from Ergun at `before` to Wen-Yu at `eps` (published,
                    // discontinuous), the printed laws' ratio to round-off.
                    EXPECT_GT(change, 0.05) << "Re " << re;  // 1.061 at least, see above
                    EXPECT_NEAR(
                        beta / last,
                        ref_wen_yu(at_reynolds(eps, re)) / ref_ergun(at_reynolds(before, re)),
                        2 * kRoundOff);
                    last = beta;
                    continue;
                }
                if (eps < 0.99) worst_away_from_one = std::max(worst_away_from_one, change);
                ASSERT_LT(change, eps < 0.99 ? 5e-3 : 0.25)
                    << core::option_name(law) << " eps " << eps << " Re " << re;
                last = beta;
            }
            RecordProperty(std::string(core::option_name(law)) + "_Re_" + std::to_string(re),
                           std::to_string(worst_away_from_one));
        }
}

TEST(DragStability, BlendIsHalfAndHalfAtTheSwitchAndMeetsErgunAndWenYuAwayFromIt) {
    // phi(0.8) = 1/2 exactly (arctan 0 = 0); phi(0.7) = arctan(1/26.25)/pi = 0.012122 and
    // phi(0.9) = 1 - that (arctan x + arctan 1/x = pi/2): the weight of the other law.
    EXPECT_EQ(gidaspow_blend_weight(0.8), 0.5);
    const double tail = std::atan(1 / 26.25) / kPi;
    EXPECT_NEAR(gidaspow_blend_weight(0.7), tail, 1e-15);
    EXPECT_NEAR(gidaspow_blend_weight(0.9), 1 - tail, 1e-15);
    for (double re : {1e-8, 1e-3, 1.0, 26.7, 500.0, 1e4}) {
        // At the switch: the mean of the two printed laws.
        const DragInput at = at_reynolds(0.8, re);
        EXPECT_NEAR(drag_beta(DragLaw::gidaspow_blended, at),
                    0.5 * (ref_ergun(at) + ref_wen_yu(at)), kRoundOff * ref_ergun(at));
        // Away from it the blend is within tail |W - E| of the law of its side: Ergun for
        // eps <= 0.7, Wen-Yu for eps >= 0.9 (phi is monotone, so the tail only shrinks).
        for (double eps : {0.36, 0.5, 0.7}) {
            const DragInput in = at_reynolds(eps, re);
            const double e = ref_ergun(in), w = ref_wen_yu(in);
            EXPECT_LE(std::abs(drag_beta(DragLaw::gidaspow_blended, in) - e),
                      tail * std::abs(w - e) * (1 + 1e-9))
                << "eps " << eps << " Re " << re;
        }
        for (double eps : {0.9, 0.95, 0.999}) {
            const DragInput in = at_reynolds(eps, re);
            const double e = ref_ergun(in), w = ref_wen_yu(in);
            EXPECT_LE(std::abs(drag_beta(DragLaw::gidaspow_blended, in) - w),
                      tail * std::abs(w - e) * (1 + 1e-9))
                << "eps " << eps << " Re " << re;
        }
    }
}

TEST(DragStability, BlendIsContinuousAcrossTheSwitchWhereTheSwitchJumps) {
    // Across eps = 0.8 -> nextafter(0.8): the switch jumps by the published ratio (Ergun /
    // Wen-Yu: 1.153 at Re 1e-8, 1.061 at 1, 1.213 at 26.7, 3.676 at 1e4; docs/references.md and
    // the sweep above), the blend by one rounding: phi moves by 83.6 x 1.1e-16 and beta by
    // 83.6 x 1.1e-16 x |W - E| / beta < 1e-13 relative.
    for (double re : {1e-8, 1.0, 26.7, 1e4}) {
        const DragInput lo = at_reynolds(0.8, re);
        DragInput hi = lo;
        hi.eps = std::nextafter(0.8, 1.0);
        const double switched = drag_beta(DragLaw::gidaspow, lo) / drag_beta(DragLaw::gidaspow, hi);
        EXPECT_GT(std::abs(switched - 1), 0.05) << "Re " << re;  // the published jump
        const double blended =
            drag_beta(DragLaw::gidaspow_blended, lo) / drag_beta(DragLaw::gidaspow_blended, hi);
        EXPECT_NEAR(blended, 1, 1e-13) << "Re " << re;
    }
}

}  // namespace
}  // namespace granair::cfd
