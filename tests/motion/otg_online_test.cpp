// Online behaviour of Otg<N>: re-planning consistency, cycle counts, allocation-free update(),
// invalid input, out-of-limit starts, phase synchronization, minimum duration, discretization.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "otg_check.hpp"
#include "support/alloc_guard.hpp"
#include "support/seed.hpp"

namespace trackpick::motion {
namespace {

template <std::size_t N>
OtgInput<N> random_input(std::mt19937_64& rng, test::Category cat) {
  OtgInput<N> in;
  for (std::size_t i = 0; i < N; ++i) {
    test::set_dof(in, i, test::random_dof(rng, cat));
  }
  return in;
}

// Plans the DoFs with the default options (time synchronization), checks every profile against
// its problem and returns the common duration (NaN when the plan fails); `indep` receives the
// per-DoF minima when given.
template <std::size_t N>
double plan_checked(const std::array<detail::DofInput, N>& in, double* indep = nullptr) {
  std::array<detail::DofWork, N> work;
  std::array<Profile, N> out;
  double own[N], T = 0.0;
  OtgError err;
  const Result r =
      detail::plan(in.data(), N, detail::PlanOptions{}, work.data(), out.data(), own, T, err);
  EXPECT_EQ(r, Result::Working) << to_string(r) << " dof " << err.dof;
  if (r != Result::Working) return NAN;
  for (std::size_t i = 0; i < N; ++i) {
    EXPECT_EQ(test::check_profile(out[i], in[i], Interface::Position, T), "") << "DoF " << i;
    if (indep) indep[i] = own[i];
  }
  return T;
}

// Re-planning from a cycle's output gives the remaining duration; feeding the output back
// reaches Finished after exactly ceil(T / dt) cycles.
template <std::size_t N>
void online_consistency(std::uint64_t seed, int problems, Synchronization sync) {
  int mismatches = 0;
  std::mt19937_64 rng(seed);
  const double dt = 0.001;
  int checked = 0;
  for (int k = 0; k < problems; ++k) {
    OtgInput<N> in = random_input<N>(rng, test::Category::Normal);
    in.synchronization = sync;
    Otg<N> otg(dt), replan(dt);
    OtgOutput<N> out;
    Result r = otg.update(in, out);
    ASSERT_FALSE(is_error(r)) << to_string(r);
    const double T = out.trajectory.duration();
    const long expected = static_cast<long>(std::ceil(T / dt - 1e-9));
    long cycles = 1;
    Trajectory<N> tr;
    OtgError err;
    while (r == Result::Working) {
      out.pass_to_input(in);
      // every 97th cycle: a fresh plan from this state must need exactly the remaining time
      if (cycles % 97 == 0) {
        const Result rr = replan.calculate(in, tr, err);
        ASSERT_FALSE(is_error(rr)) << to_string(rr);
        ++checked;
        if (is_error(rr) || std::abs(tr.duration() - (T - out.time)) > 1e-9) {
          ++mismatches;
          ADD_FAILURE() << "problem " << k << " cycle " << cycles << ": re-plan " << tr.duration()
                        << " vs remaining " << T - out.time;
        }
      }
      r = otg.update(in, out);
      ASSERT_FALSE(is_error(r));
      EXPECT_FALSE(out.new_calculation) << "fed-back output must not trigger a re-plan";
      ++cycles;
      ASSERT_LT(cycles, 1000000);
    }
    EXPECT_EQ(r, Result::Finished);
    EXPECT_EQ(cycles, std::max(1L, expected)) << "T = " << T;
  }
  EXPECT_GT(checked, problems);
  std::printf("re-plan checks: %d, mismatches beyond 1e-9: %d\n", checked, mismatches);
  EXPECT_EQ(mismatches, 0);
}

TEST(OtgOnline, ReplanGivesRemainingDuration1Dof) {
  online_consistency<1>(trackpick::test::test_seed(31),
                        static_cast<int>(trackpick::test::test_scale(300)), Synchronization::Time);
}
TEST(OtgOnline, ReplanGivesRemainingDuration7DofTimeSync) {
  online_consistency<7>(trackpick::test::test_seed(37),
                        static_cast<int>(trackpick::test::test_scale(60)), Synchronization::Time);
}

// A start that overshoots vmax unless it reaches the target first (a0 > 0 with v0 + a0^2/2j >
// vmax): the direct motions end at a bounded duration, longer ones need the brake first. Time
// sync with a slower DoF must use the braked motion, not fail (3-DoF suite, seed 13, problem 8251).
TEST(OtgOnline, InevitableOvershootIsBlockedThenBrakes) {
  const detail::DofInput d{3.1694625632582318,  -669.34125193470481, 816.02889941998581,
                           -8.0561152801235618, 657.07256845341033,  721.01669080502199,
                           705.55894832343574,  -705.55894832343574, 888.22829945603576,
                           -888.22829945603576, 204.50876546543122};
  detail::DofWork w;
  ASSERT_TRUE(detail::step1(d, Interface::Position, w));
  ASSERT_GE(w.n_blocked, 1);
  for (const double T :
       {w.t_min, w.blocked_hi[w.n_blocked - 1], w.blocked_hi[w.n_blocked - 1] + 3.0}) {
    Profile p;
    ASSERT_TRUE(detail::step2(d, Interface::Position, w, T, p)) << "T = " << T;
    EXPECT_EQ(test::check_profile(p, d, Interface::Position, T), "") << "T = " << T;
  }
  Profile p;
  EXPECT_FALSE(
      detail::step2(d, Interface::Position, w, 0.5 * (w.blocked_lo[0] + w.blocked_hi[0]), p));
  // with a DoF that needs 30 s
  std::array<detail::DofInput, 2> in{
      d, detail::DofInput{0, 0, 0, 3000, 0, 0, 100, -100, 100, -100, 100}};
  EXPECT_GT(plan_checked(in), w.blocked_hi[w.n_blocked - 1]);
}

// Re-plans that the consistency suite got wrong with some TRACKPICK_SEED values, captured as
// explicit states (the remaining duration T - t of the followed trajectory is known):
//  - inside a profile's last ramp, where the ramps before and after it have zero length and the
//    family root is ill-conditioned (seed 1 7-DoF problem 3 DoF 6; seed 12 problem 52; seed 777
//    problem 12; seed 42 problem 3 with the cruise step 2).
// one DoF's re-plan and the remaining duration of the trajectory it was taken from
struct Case {
  detail::DofInput d;
  double remaining;
};

TEST(OtgOnline, ReplanFromInsideTheLastRampOrBrakeGivesRemainingDuration) {
  const Case cases[] = {
      {{0.98930649078850996, 0.053059859678363852, -0.50860697337425265, 0.97959150273818985,
        -0.15157488742760933, -1.0609013436220376, 0.6483676513862664, -0.6483676513862664,
        1.5942791809412493, -1.5942791809412493, 2.1179946704877692},
       67.093762870581457 - 66.832999999955064},
      {{0.90079606847948102, 0.23773898773151186, 0.48767387997928319, 0.90365065703379277,
        0.24341168939782304, 0.46855454561515864, 1.184886680522206, -1.184886680522206,
        1.7221628032136607, -1.7221628032136607, 1.611441256112093},
       65.777864741709323 - 65.765999999949969},
      {{0.09952489129775216, 0.40021271671867131, -0.83616832123432117, 0.10207385126879265,
        0.39480542437315946, -0.85039316305353041, 0.96436975039673722, -0.96436975039673722,
        2.1767914091785792, -2.1767914091785792, 2.2183995981167799},
       60.53441220892735 - 60.527999999949635},
      {{-0.68167364511037121, -0.17402957201562863, 0.21669855136567329, -0.682785041362449,
        -0.17261067536759556, 0.22586239852586198, 0.8067022427591457, -0.8067022427591457,
        0.81929927779970102, -0.81929927779970102, 1.4291248448139584},
       60.53441220892735 - 60.527999999949635},
      {{-0.14923138068249031, 0.31779965303066748, -0.94420966498247716, -0.14920238676871134,
        0.31771348608291261, -0.94447042904723888, 0.87888490230685634, -0.87888490230685634,
        1.6034404462757827, -1.6034404462757827, 2.8578237432138085},
       5.4320912456780466 - 5.4320000000001487},
  };
  for (const Case& c : cases) {
    detail::DofWork w;
    ASSERT_TRUE(detail::step1(c.d, Interface::Position, w));
    EXPECT_NEAR(w.t_min, c.remaining, 1e-9) << "p0 = " << c.d.p0;
    Profile p;
    ASSERT_TRUE(detail::step2(c.d, Interface::Position, w, c.remaining, p));
    EXPECT_EQ(test::check_profile(p, c.d, Interface::Position, c.remaining), "");
  }
  // the whole 7-DoF re-plan of seed 1, problem 3, cycle 66833 (DoF 6 is the one above)
  std::array<detail::DofInput, 7> in{{
      {-0.72989180670189591, 0.20114657941010494, -0.11163948238851729, -0.68662949728969302,
       0.10998268087742835, -0.58756971341203112, 0.71088562478918815, -0.71088562478918815,
       2.1589139881048793, -2.1589139881048793, 1.8251456960887575},
      {0.14392008952279717, -0.1606700026515494, -0.13951644362207538, 0.096514499412768684,
       -0.20585698799949215, -0.20705885860095474, 0.36589148849374536, -0.36589148849374536,
       1.2057406280901317, -1.2057406280901317, 0.25901852827679478},
      {0.035910003683997466, -0.30402960955478642, -0.27608091103179278, -0.052014219273555318,
       -0.36748723613731527, -0.21062662083501546, 1.16257377865627, -1.16257377865627,
       0.62552669627930579, -0.62552669627930579, 0.2510107748068105},
      {0.059665800778431477, -0.52981864881246632, 0.029413927179757549, -0.067747488333021355,
       -0.41005008484997468, 0.88918743408605649, 1.2724489835942632, -1.2724489835942632,
       1.1332039954316127, -1.1332039954316127, 3.2971469628363885},
      {0.50098201837532019, -0.88754495046214499, -1.4836430331414039, 0.22812487942932624,
       -1.1706115846983782, -0.68742245295524984, 1.5974859177688476, -1.5974859177688476,
       1.5845708565461607, -1.5845708565461607, 3.0534277302344695},
      {-1.0118902534871606, 0.76634896594240787, 0.27049709600399563, -0.81070665165859979,
       0.74659233435212813, -0.42202657980530167, 1.8848781967896928, -1.8848781967896928,
       0.42660213743563319, -0.42660213743563319, 2.655760285755826},
      cases[0].d,
  }};
  EXPECT_NEAR(plan_checked(in), cases[0].remaining, 1e-9);
}

// The brake prefix is the time-optimal return into the limits and the main part the time-optimal
// motion from its end, so a re-plan from any state along the brake (still outside the limits, or
// just back inside) needs exactly the remaining duration. Starts outside the limits (1-DoF and
// 7-DoF time sync), re-planned at 16 points of the brake and 4 of the main part.
std::string dof_text(const detail::DofInput& d) {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g", d.p0, d.v0,
                d.a0, d.pt, d.vt, d.at, d.vmax, d.vmin, d.amax, d.amin, d.jmax);
  return buf;
}

template <std::size_t N>
void replan_along_the_brake(std::uint64_t seed, int problems) {
  std::mt19937_64 rng(seed);
  int checked = 0, mismatches = 0, braked = 0;
  for (int k = 0; k < problems; ++k) {
    std::array<detail::DofInput, N> in;
    for (auto& d : in) d = test::random_dof(rng, test::Category::OutsideLimits);
    std::array<detail::DofWork, N> work;
    std::array<Profile, N> out;
    double indep[N], T = 0.0;
    OtgError err;
    ASSERT_EQ(
        detail::plan(in.data(), N, detail::PlanOptions{}, work.data(), out.data(), indep, T, err),
        Result::Working);
    double tb = 0.0;
    for (std::size_t i = 0; i < N; ++i) {
      double b = 0.0;
      for (std::size_t q = 0; q < out[i].n_brake; ++q) b += out[i].t[q];
      tb = std::max(tb, b);
    }
    if (tb == 0.0) continue;
    ++braked;
    for (int q = 1; q <= 20; ++q) {
      const double t = q <= 16 ? tb * q / 16.0 : tb + (T - tb) * (q - 16) / 5.0;
      std::array<detail::DofInput, N> re = in;
      for (std::size_t i = 0; i < N; ++i) {
        const KinState st = out[i].at(t);
        re[i].p0 = st.p;
        re[i].v0 = st.v;
        re[i].a0 = st.a;
      }
      std::array<detail::DofWork, N> w2;
      std::array<Profile, N> o2;
      double i2[N], T2 = 0.0;
      const Result r =
          detail::plan(re.data(), N, detail::PlanOptions{}, w2.data(), o2.data(), i2, T2, err);
      ++checked;
      if (r != Result::Working || std::abs(T2 - (T - t)) > 1e-8 * (1.0 + T)) {
        ++mismatches;
        ADD_FAILURE() << "problem " << k << " at " << t << " of brake " << tb << ": re-plan " << T2
                      << " vs remaining " << T - t << "; DoF 0: " << dof_text(in[0]);
      }
    }
  }
  std::printf("brake re-plans (%zu DoF): %d problems braked, %d checks, %d mismatches\n", N, braked,
              checked, mismatches);
  EXPECT_GT(braked, problems / 2);
  EXPECT_EQ(mismatches, 0);
}

TEST(OtgOnline, ReplanAlongTheBrakeGivesRemainingDuration1Dof) {
  replan_along_the_brake<1>(trackpick::test::test_seed(71),
                            static_cast<int>(trackpick::test::test_scale(600)));
}
TEST(OtgOnline, ReplanAlongTheBrakeGivesRemainingDuration7DofTimeSync) {
  replan_along_the_brake<7>(trackpick::test::test_seed(73),
                            static_cast<int>(trackpick::test::test_scale(100)));
}

// Limits drawn independently over 10..1e6 (the high-limits benchmark set): a DoF at v0 = -2.4e5
// with amax = 14 needs 5.5e4 s, and the others synchronize to that with a cruise of hours. The
// ramp before the cruise ends at a = 0 only up to rounding (1e-13), which that long a phase
// integrated into a 5e-5 position miss: the fixed-duration profile was rejected and time sync
// failed (187 of the set's 2,000 problems). An end acceleration within the rounding of its ramp
// is zero.
TEST(OtgOnline, TimeSyncToHoursKeepsTheCruiseExact) {
  const detail::DofInput fast{-8.539024745129689,  -120.4656029621985,  808.64261871154952,
                              8.9553096926222686,  103.3968241644604,   2256.5917436969471,
                              954.80754836555116,  -954.80754836555116, 4715.9282341927719,
                              -4715.9282341927719, 3418.4065993112458};
  const detail::DofInput slow{7.4628626787813124,  -239695.11064694246, -13.973949068354402,
                              8.4034046192022753,  -307725.20513619884, -15.683766502251409,
                              388897.63345286419,  -388897.63345286419, 20.160735795502916,
                              -20.160735795502916, 788.29208519372582};
  detail::DofWork w;
  ASSERT_TRUE(detail::step1(fast, Interface::Position, w));
  for (double T = 10.0; T < 2e5; T *= 1.7) {
    Profile p;
    ASSERT_TRUE(detail::step2(fast, Interface::Position, w, T, p)) << "T = " << T;
    EXPECT_EQ(test::check_profile(p, fast, Interface::Position, T), "") << "T = " << T;
  }
  double indep[2];
  const double T = plan_checked(std::array<detail::DofInput, 2>{fast, slow}, indep);
  EXPECT_GT(indep[1], 5e4);
  EXPECT_NEAR(T, indep[1], 1e-9 * indep[1]);
}

// A re-plan with 3.8e-5 s left inside every DoF's last ramp (seed 1 at TRACKPICK_SCALE=5, 7-DoF
// problem 98, cycle 16878): the jerk's share of DoF 1's remaining motion (1e-14) is below the
// rounding of its family polynomial's coefficients, so the family lost the single-ramp corner and
// DoF 1's minimum was a 4.8 s loop. The single ramp is the shortest motion and must be found.
TEST(OtgOnline, ReplanWithMicrosecondsLeftInTheLastRampIsTheRamp) {
  const double remaining = 3.8105571849911257e-05;
  std::array<detail::DofInput, 7> in{{
      {-0.08273045685849717, -0.57299895310152493, -0.10597061952504211, -0.0827522913882075,
       -0.57300299088974249, -0.10595577452064973, 1.1939052788061204, -1.1939052788061204,
       0.56161067990844171, -0.56161067990844171, 0.38957568858820563},
      {0.1409825321821272, 0.4812903297653599, -0.77961830343841942, 0.1410008714593296,
       0.48126062113185386, -0.77966198341255577, 1.1469825269832576, -1.1469825269832576,
       0.93511724139629049, -0.93511724139629049, 1.1462883776086532},
      {0.20085028223519497, -0.86978440354092734, 0.18340171413559375, 0.20081713873627893,
       -0.86977741373960649, 0.18346333901240286, 0.98696840597410818, -0.98696840597410818,
       0.34051982104763762, -0.34051982104763762, 1.6172143289744194},
      {0.50861498558008877, 0.47436857779571123, -0.22665691993758452, 0.50863306150142629,
       0.47435993970404444, -0.22671990900770578, 0.74712578305465849, -0.74712578305465849,
       1.4413121355958252, -1.4413121355958252, 1.6530146921920901},
      {0.24455568073594192, 0.23453130203187428, 0.11045327885842521, 0.24456461776549032,
       0.23453550951063162, 0.11037945259511638, 1.2983154324738759, -1.2983154324738759,
       2.0511148496152458, -2.0511148496152458, 1.9374138668692655},
      {0.061471140792371953, 0.92489494396663008, 0.57782066962562517, 0.06150638486257165,
       0.92491696064564199, 0.57774151964162057, 1.2865986931177467, -1.2865986931177467,
       1.1574732601600186, -1.1574732601600186, 2.0771236373028916},
      {0.10559776817169206, 0.95921844709888116, 0.077703904106350807, 0.10563431979553939,
       0.9592214059635551, 0.077594364885204728, 1.9776954848866024, -1.9776954848866024,
       0.24450250074213359, -0.24450250074213359, 2.8746247811437082},
  }};
  // DoF 1 alone: the ramp is its minimum, and durations between it and the next profile are
  // blocked (there is no time to spare inside a single ramp)
  detail::DofWork w;
  ASSERT_TRUE(detail::step1(in[1], Interface::Position, w));
  EXPECT_NEAR(w.t_min, remaining, 1e-9);
  ASSERT_GE(w.n_blocked, 1);
  EXPECT_NEAR(w.blocked_lo[0], w.t_min, 1e-12);
  EXPECT_GT(w.blocked_hi[0], 1.0);
  Profile p;
  EXPECT_FALSE(detail::step2(in[1], Interface::Position, w, 0.5, p));
  // the same with no family profile at all (seed 5 at scale 5, problem 197, DoF 4: 1.4e-4 s
  // left); and 3.6e-7 s before the last switch, where the ramp misses the target by 1e-6 and
  // the exact two-ramp profile is the minimum (seed 3 at scale 5, problem 49, DoF 1)
  const Case more[] = {
      {{0.81719568568492384, -0.14230488813506786, 1.1344616928704139, 0.81717593000841515,
        -0.14214728263992601, 1.1348215873389671, 1.9105963356939866, -1.9105963356939866,
        2.1503550492181316, -2.1503550492181316, 2.5909708904172328},
       0.00013890332380483983},
      {{0.53780576889816312, -0.33270016479870262, -1.2550519869156935, 0.11261765076260088,
        -0.37956383195289528, 1.1405331755308685, 1.3220440483280642, -1.3220440483280642,
        1.7897902286876581, -1.7897902286876581, 2.927053262215471},
       0.81842968779879399},
  };
  for (const Case& c : more) {
    ASSERT_TRUE(detail::step1(c.d, Interface::Position, w));
    EXPECT_NEAR(w.t_min, c.remaining, 1e-9) << "p0 = " << c.d.p0;
    ASSERT_TRUE(detail::step2(c.d, Interface::Position, w, c.remaining, p));
    EXPECT_EQ(test::check_profile(p, c.d, Interface::Position, c.remaining), "");
  }
  double indep[7];
  EXPECT_NEAR(plan_checked(in, indep), remaining, 1e-9);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(indep[i], remaining, 1e-9) << "DoF " << i;
}

// A micro-scale motion exactly on a moving target (|v| = 5e-7) next to slower DoFs: only the
// zero duration and loops of at least the shortest one are realizable, although accept()'s
// absolute position tolerance would pass a shorter profile that misses the target by 1e-11
// (3-DoF property suite, seed 13, problem 48535, with the corner retry of step 1)
TEST(OtgOnline, MicroScaleMovingTargetKeepsItsShortestLoop) {
  std::array<detail::DofInput, 3> in{{
      {5e-07, -5e-07, -5e-07, 5e-07, 0, 0, 1, -1, 1, -1, 4},
      {0, 0, 0, 0, -5e-07, -5e-07, 0.5, -0.5, 2, -2, 1},
      {0, -5e-07, 0, 0, -5e-07, 0, 0.5, -0.5, 0.5, -0.5, 0.5},
  }};
  // the shortest loop of DoF 2: four ramps of T/4 raise the velocity by 1e-6 and back
  EXPECT_NEAR(plan_checked(in), 4.0 * std::sqrt(1e-6 / 0.5), 1e-9);
}

TEST(OtgOnline, UpdateAllocatesNothing) {
  if (!trackpick::test::alloc_guard_available()) GTEST_SKIP() << "sanitizer build";
  std::mt19937_64 rng(trackpick::test::test_seed(41));
  Otg<7> otg(0.001);
  OtgOutput<7> out;
  std::size_t allocations = 0;
  for (int k = 0; k < 40; ++k) {
    for (int c = 0; c < static_cast<int>(test::Category::kCount); ++c) {
      OtgInput<7> in = random_input<7>(rng, static_cast<test::Category>(c));
      in.synchronization = k % 3 == 0 ? Synchronization::Phase : Synchronization::Time;
      in.control_interface = k % 5 == 0 ? Interface::Velocity : Interface::Position;
      trackpick::test::AllocGuard g;
      for (int cyc = 0; cyc < 5; ++cyc) {
        const Result r = otg.update(in, out);
        (void)r;
        out.pass_to_input(in);
      }
      allocations += g.count();
    }
  }
  EXPECT_EQ(allocations, 0u);
}

TEST(OtgOnline, RuntimeDofVariantMatchesFixed) {
  std::mt19937_64 rng(trackpick::test::test_seed(43));
  Otg<3> fixed(0.001);
  Otg<0> dyn(3, 0.001);
  OtgOutput<3> of;
  OtgOutput<0> od(3);
  for (int k = 0; k < 50; ++k) {
    OtgInput<3> in;
    OtgInput<0> ind(3);
    for (std::size_t i = 0; i < 3; ++i) {
      const detail::DofInput d = test::random_dof(rng, test::Category::Normal);
      test::set_dof(in, i, d);
      test::set_dof(ind, i, d);
    }
    ASSERT_FALSE(is_error(fixed.update(in, of)));
    ASSERT_FALSE(is_error(dyn.update(ind, od)));
    EXPECT_DOUBLE_EQ(of.trajectory.duration(), od.trajectory.duration());
    for (std::size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(of.new_position[i], od.new_position[i]);
  }
}

TEST(OtgOnline, InvalidInputNamesDofAndField) {
  Otg<3> otg(0.001);
  OtgOutput<3> out;
  OtgInput<3> base;
  for (std::size_t i = 0; i < 3; ++i) {
    base.max_velocity[i] = 1.0;
    base.max_acceleration[i] = 1.0;
    base.max_jerk[i] = 1.0;
    base.target_position[i] = 0.5;
  }
  struct Case {
    std::size_t dof;
    Field field;
    void (*mutate)(OtgInput<3>&, std::size_t);
  };
  const Case cases[] = {
      {1, Field::CurrentPosition,
       [](OtgInput<3>& in, std::size_t i) { in.current_position[i] = NAN; }},
      {2, Field::TargetVelocity,
       [](OtgInput<3>& in, std::size_t i) { in.target_velocity[i] = 1.5; }},
      {0, Field::TargetAcceleration,
       [](OtgInput<3>& in, std::size_t i) { in.target_acceleration[i] = -2.0; }},
      {1, Field::MaxJerk, [](OtgInput<3>& in, std::size_t i) { in.max_jerk[i] = 0.0; }},
      {2, Field::MaxVelocity, [](OtgInput<3>& in, std::size_t i) { in.max_velocity[i] = -1.0; }},
      {0, Field::MaxAcceleration,
       [](OtgInput<3>& in, std::size_t i) { in.max_acceleration[i] = NAN; }},
      // reaching v = 1 = vmax with a < 0 means coming from above the limit
      {1, Field::TargetAcceleration,
       [](OtgInput<3>& in, std::size_t i) {
         in.target_velocity[i] = 1.0;
         in.target_acceleration[i] = -0.5;
       }},
  };
  for (const Case& c : cases) {
    OtgInput<3> in = base;
    c.mutate(in, c.dof);
    const Result r = otg.update(in, out);
    EXPECT_EQ(r, Result::ErrorInvalidInput) << to_string(c.field);
    EXPECT_EQ(out.error.dof, static_cast<int>(c.dof));
    EXPECT_EQ(out.error.field, c.field) << to_string(out.error.field);
  }
  OtgInput<3> in = base;
  in.min_velocity = DofVector<3>{-1.0, 0.5, -1.0};
  EXPECT_EQ(otg.update(in, out), Result::ErrorInvalidInput);
  EXPECT_EQ(out.error.field, Field::MinVelocity);
  EXPECT_EQ(out.error.dof, 1);
  in = base;
  in.minimum_duration = -1.0;
  EXPECT_EQ(otg.update(in, out), Result::ErrorInvalidInput);
  EXPECT_EQ(out.error.field, Field::MinimumDuration);
}

// A just-lowered limit: the start is outside, the output returns inside as fast as the jerk
// allows and never leaves again.
TEST(OtgOnline, StartOutsideLimitsIsBroughtBack) {
  Otg<1> otg(0.001);
  OtgOutput<1> out;
  OtgInput<1> in;
  in.current_velocity[0] = 2.0;      // limit lowered to 1
  in.current_acceleration[0] = 1.5;  // above the limit 1
  in.target_position[0] = 3.0;
  in.max_velocity[0] = 1.0;
  in.max_acceleration[0] = 1.0;
  in.max_jerk[0] = 2.0;
  Result r = otg.update(in, out);
  ASSERT_EQ(r, Result::Working);
  const Profile& p = out.trajectory.profile(0);
  ASSERT_GT(p.n_brake, 0u);
  double t_brake = 0.0;
  for (std::size_t i = 0; i < p.n_brake; ++i) t_brake += p.t[i];
  // fastest return of the velocity: jerk -2 until a = -1, hold; v from 2 + a0^2/2j = 2.5625
  bool inside = false;
  double t = 0.0;
  while (r == Result::Working) {
    out.pass_to_input(in);
    t = out.time;
    const bool now_inside =
        out.new_velocity[0] <= 1.0 + 1e-9 && out.new_acceleration[0] <= 1.0 + 1e-9 &&
        out.new_acceleration[0] >= -1.0 - 1e-9 && out.new_velocity[0] >= -1.0 - 1e-9;
    if (t > t_brake + 1e-9) {
      EXPECT_TRUE(now_inside) << "t = " << t;
    }
    inside = inside || now_inside;
    r = otg.update(in, out);
  }
  EXPECT_EQ(r, Result::Finished);
  EXPECT_TRUE(inside);
  EXPECT_NEAR(out.new_position[0], 3.0, 1e-8);
  EXPECT_LT(t_brake, 3.0);
}

TEST(OtgOnline, PhaseSyncIsAStraightLine) {
  std::mt19937_64 rng(trackpick::test::test_seed(47));
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int straight = 0;
  for (int k = 0; k < 300; ++k) {
    OtgInput<3> in;
    double dir[3] = {U(rng), U(rng), U(rng)};
    const double s0 = U(rng), sv = 0.3 * U(rng), sa = 0.3 * U(rng), st = 0.2 * U(rng);
    for (std::size_t i = 0; i < 3; ++i) {
      in.current_position[i] = U(rng);
      in.target_position[i] = in.current_position[i] + 2.0 * s0 * dir[i];
      in.current_velocity[i] = sv * dir[i];
      in.current_acceleration[i] = sa * dir[i];
      in.target_velocity[i] = st * dir[i];
      in.target_acceleration[i] = 0.0;
      in.max_velocity[i] = 1.0 + 0.5 * (1 + U(rng));
      in.max_acceleration[i] = 1.0 + 0.5 * (1 + U(rng));
      in.max_jerk[i] = 2.0 + (1 + U(rng));
    }
    in.synchronization = Synchronization::Phase;
    Otg<3> otg(0.001);
    OtgOutput<3> out;
    ASSERT_FALSE(is_error(otg.update(in, out)));
    const auto& tr = out.trajectory;
    DofVector<3> p, v, a, j;
    double dev = 0.0;
    const double L = std::sqrt((in.target_position[0] - in.current_position[0]) *
                                   (in.target_position[0] - in.current_position[0]) +
                               (in.target_position[1] - in.current_position[1]) *
                                   (in.target_position[1] - in.current_position[1]) +
                               (in.target_position[2] - in.current_position[2]) *
                                   (in.target_position[2] - in.current_position[2]));
    if (L < 1e-6) continue;
    for (int s = 0; s <= 200; ++s) {
      tr.at_time(tr.duration() * s / 200.0, p, v, a, j);
      // distance of p from the line start + u * lambda
      double u[3], d[3], lam = 0.0;
      for (int i = 0; i < 3; ++i) {
        u[i] = (in.target_position[i] - in.current_position[i]) / L;
        d[i] = p[i] - in.current_position[i];
        lam += d[i] * u[i];
      }
      for (int i = 0; i < 3; ++i) dev = std::max(dev, std::abs(d[i] - lam * u[i]));
    }
    EXPECT_LE(dev, 1e-9) << "problem " << k;
    for (std::size_t i = 0; i < 3; ++i) {
      detail::DofInput d{
          in.current_position[i],  in.current_velocity[i], in.current_acceleration[i],
          in.target_position[i],   in.target_velocity[i],  in.target_acceleration[i],
          in.max_velocity[i],      -in.max_velocity[i],    in.max_acceleration[i],
          -in.max_acceleration[i], in.max_jerk[i]};
      EXPECT_EQ(test::check_profile(tr.profile(i), d, Interface::Position, tr.duration()), "");
    }
    ++straight;
  }
  EXPECT_GT(straight, 250);
}

TEST(OtgOnline, PhaseSyncFallsBackToTimeWhenNotCollinear) {
  OtgInput<2> in;
  in.target_position = {1.0, 0.5};
  in.current_velocity = {0.0, 0.3};  // not along the line
  in.max_velocity = {1.0, 1.0};
  in.max_acceleration = {1.0, 1.0};
  in.max_jerk = {1.0, 1.0};
  in.synchronization = Synchronization::Phase;
  Otg<2> otg(0.001);
  OtgOutput<2> out;
  ASSERT_FALSE(is_error(otg.update(in, out)));
  EXPECT_NEAR(out.trajectory.profile(0).duration, out.trajectory.profile(1).duration, 1e-12);
  EXPECT_NEAR(out.trajectory.duration(),
              std::max(out.trajectory.independent_min_durations()[0],
                       out.trajectory.independent_min_durations()[1]),
              1e-12);
}

TEST(OtgOnline, MinimumDurationAndDiscretization) {
  OtgInput<2> in;
  in.target_position = {1.0, -0.3};
  in.max_velocity = {1.0, 1.0};
  in.max_acceleration = {1.0, 1.0};
  in.max_jerk = {1.0, 1.0};
  Otg<2> otg(0.001);
  Trajectory<2> tr;
  OtgError err;
  ASSERT_FALSE(is_error(otg.calculate(in, tr, err)));
  const double tmin = tr.duration();
  in.minimum_duration = tmin + 0.7;
  ASSERT_FALSE(is_error(otg.calculate(in, tr, err)));
  EXPECT_NEAR(tr.duration(), tmin + 0.7, 1e-12);
  in.minimum_duration.reset();
  in.duration_discretization = DurationDiscretization::Discrete;
  ASSERT_FALSE(is_error(otg.calculate(in, tr, err)));
  const double cycles = tr.duration() / 0.001;
  EXPECT_NEAR(cycles, std::round(cycles), 1e-6);
  EXPECT_GE(tr.duration(), tmin);
  EXPECT_LT(tr.duration(), tmin + 0.001 + 1e-12);
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(tr.profile(i).end().p, in.target_position[i], 1e-8);
}

TEST(OtgOnline, PositionExtremaAndQueries) {
  OtgInput<1> in;
  in.current_velocity[0] = 1.0;  // moving away from a target behind: overshoot then return
  in.target_position[0] = -0.2;
  in.max_velocity[0] = 2.0;
  in.max_acceleration[0] = 1.0;
  in.max_jerk[0] = 1.0;
  Otg<1> otg(0.001);
  Trajectory<1> tr;
  OtgError err;
  ASSERT_FALSE(is_error(otg.calculate(in, tr, err)));
  const PositionExtrema e = tr.position_extrema(0);
  double pmax = -1e9, pmin = 1e9;
  DofVector<1> p, v, a, j;
  for (int s = 0; s <= 20000; ++s) {
    tr.at_time(tr.duration() * s / 20000.0, p, v, a, j);
    pmax = std::max(pmax, p[0]);
    pmin = std::min(pmin, p[0]);
  }
  EXPECT_NEAR(e.max, pmax, 1e-6);
  EXPECT_NEAR(e.min, pmin, 1e-9);
  EXPECT_GT(e.max, 0.3);
  tr.at_time(e.t_max, p, v, a, j);
  EXPECT_NEAR(v[0], 0.0, 1e-9);
}

TEST(OtgOnline, VelocityInterfaceReachesTargetVelocity) {
  OtgInput<2> in;
  in.control_interface = Interface::Velocity;
  in.current_velocity = {0.5, -0.2};
  in.current_acceleration = {0.3, 0.0};
  in.target_velocity = {-0.8, 0.4};
  in.max_velocity = {1.0, 1.0};
  in.max_acceleration = {1.0, 0.5};
  in.max_jerk = {2.0, 1.0};
  Otg<2> otg(0.001);
  OtgOutput<2> out;
  Result r = Result::Working;
  int cycles = 0;
  while ((r = otg.update(in, out)) == Result::Working) {
    out.pass_to_input(in);
    ++cycles;
    ASSERT_LT(cycles, 100000);
  }
  ASSERT_EQ(r, Result::Finished);
  EXPECT_NEAR(out.new_velocity[0], -0.8, 1e-8);
  EXPECT_NEAR(out.new_velocity[1], 0.4, 1e-8);
  EXPECT_NEAR(out.trajectory.profile(0).duration, out.trajectory.profile(1).duration, 1e-12);
}

TEST(OtgOnline, ReportsCalculationTime) {
  OtgInput<1> in;
  in.target_position[0] = 1.0;
  in.max_velocity[0] = in.max_acceleration[0] = in.max_jerk[0] = 1.0;
  Otg<1> otg(0.001);
  OtgOutput<1> out;
  ASSERT_FALSE(is_error(otg.update(in, out)));
  EXPECT_TRUE(out.new_calculation);
  EXPECT_GT(out.calculation_duration_us, 0.0);
}

}  // namespace
}  // namespace trackpick::motion
