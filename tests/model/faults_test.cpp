// The fault settings (sim/faults.hpp): the `--faults` spec and the cell file's `faults:` section
// parse, round-trip and refuse bad input with an error naming the key and its range; the
// extrinsic error has exactly the requested magnitude, in a seeded direction.
#include "trackpick/model/faults.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::model {
namespace {

std::string error_of(const std::string& spec) {
  try {
    (void)parse_fault_spec(spec);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FaultSpec, ParsesTheIssueFaultsAndRoundTrips) {
  const FaultConfig f = parse_fault_spec("drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1");
  EXPECT_DOUBLE_EQ(f.drop_fraction, 0.3);
  EXPECT_DOUBLE_EQ(f.latency_s, 0.1);
  EXPECT_DOUBLE_EQ(f.belt_speed_change, 0.3);
  EXPECT_DOUBLE_EQ(f.extrinsic_translation_m, 0.005);
  EXPECT_DOUBLE_EQ(f.extrinsic_rotation_deg, 1.0);
  EXPECT_EQ(f.seed, 0u);
  EXPECT_TRUE(f.any());
  EXPECT_TRUE(f.cameras());
  EXPECT_EQ(parse_fault_spec(to_spec(f)), f);
  const FaultConfig g = parse_fault_spec("latency=0.05,seed=9");
  EXPECT_EQ(g.seed, 9u);
  EXPECT_EQ(parse_fault_spec(to_spec(g)), g);
  EXPECT_FALSE(parse_fault_spec("none").any());
  EXPECT_FALSE(parse_fault_spec("").any());
  EXPECT_EQ(to_spec(FaultConfig{}), "none");
}

TEST(FaultSpec, BadSpecsAreRefusedNamingTheKeyAndRange) {
  struct Case {
    const char* spec;
    std::vector<const char*> expect;
  };
  const Case cases[] = {
      {"drop=1.2", {"drop", "1.2", "[0, 0.9]"}},
      {"drop=abc", {"drop", "abc", "needs a number"}},
      {"latency=-0.1", {"latency", "[0, 0.5] s"}},
      {"belt=0.8", {"belt", "[0, 0.5]"}},
      {"extrinsic=0.005", {"extrinsic", "METRES/DEGREES"}},
      {"extrinsic=0.1/1", {"extrinsic translation", "[0, 0.05] m"}},
      {"extrinsic=0.005/9", {"extrinsic rotation", "[0, 5] deg"}},
      {"jitter=0.1", {"unknown fault 'jitter'", "valid: drop, latency, belt, extrinsic, seed"}},
      {"drop", {"'drop' is not key=value"}},
      {"drop=0.1,drop=0.2", {"'drop' given twice"}},
      {"seed=-3", {"seed", "integer"}},
      {"drop=0.3,,latency=0.1", {"is not key=value"}},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.spec);
    ASSERT_FALSE(e.empty()) << c.spec << " was accepted";
    EXPECT_NE(e.find("--faults"), std::string::npos) << e;
    for (const char* want : c.expect)
      EXPECT_NE(e.find(want), std::string::npos) << c.spec << ": " << e;
  }
}

// the default cell file with a faults: section
std::string load_with_faults(const std::string& section, FaultConfig* out = nullptr) {
  std::ifstream in(default_data_dir() + "/cell.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // drop a section the shipped file may have, then append ours
  if (const auto pos = text.find("\nfaults:"); pos != std::string::npos) {
    auto end = text.find("\n", pos + 1);
    while (end != std::string::npos && end + 1 < text.size() &&
           (text[end + 1] == ' ' || text[end + 1] == '#'))
      end = text.find("\n", end + 1);
    text.erase(pos, end == std::string::npos ? std::string::npos : end - pos);
  }
  text += "\nfaults:\n" + section;
  const std::string name = std::string("trackpick_faults_test_") +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                           std::to_string(::getpid()) + ".yaml";
  const auto path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  std::string err;
  try {
    const CellConfig c = load_cell_config(path);
    if (out) *out = c.faults;
  } catch (const ConfigError& e) {
    err = e.what();
  }
  std::filesystem::remove(path);
  return err;
}

TEST(FaultSection, TheCellFileFaultsSectionIsReadAndValidated) {
  FaultConfig f;
  ASSERT_EQ(load_with_faults(
                "  drop_fraction: 0.3\n  latency_s: 0.1\n  belt_speed_change: 0.3\n"
                "  extrinsic_translation_m: 0.005\n  extrinsic_rotation_deg: 1.0\n  seed: 4\n",
                &f),
            "");
  EXPECT_EQ(f, parse_fault_spec("drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1,seed=4"));
  std::string e = load_with_faults("  drop_fraction: 0.95\n");
  EXPECT_NE(e.find("faults.drop_fraction"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 0.9]"), std::string::npos) << e;
  e = load_with_faults("  latency_ms: 100\n");
  EXPECT_NE(e.find("latency_ms"), std::string::npos) << e;
  EXPECT_NE(e.find("latency_s"), std::string::npos) << e;  // the allowed keys are listed
  e = load_with_faults("  extrinsic_rotation_deg: 10\n");
  EXPECT_NE(e.find("faults.extrinsic_rotation_deg"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 5]"), std::string::npos) << e;
}

TEST(ExtrinsicError, HasTheRequestedMagnitudeInASeededDirection) {
  FaultConfig f;
  f.extrinsic_translation_m = 0.005;
  f.extrinsic_rotation_deg = 1.0;
  Eigen::Vector3d first_t, first_axis;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const Eigen::Isometry3d E = extrinsic_error(f, seed);
    EXPECT_NEAR(E.translation().norm(), 0.005, 1e-12);
    const Eigen::AngleAxisd aa(E.linear());
    EXPECT_NEAR(aa.angle() * 180.0 / M_PI, 1.0, 1e-9);
    EXPECT_TRUE(E.isApprox(extrinsic_error(f, seed))) << "deterministic";
    if (seed == 1) {
      first_t = E.translation();
      first_axis = aa.axis();
    } else {
      EXPECT_GT((E.translation() - first_t).norm(), 1e-6) << "the direction depends on the seed";
    }
  }
  // applied on the camera pose: the used camera is off the true one by exactly that much
  Eigen::Isometry3d T_true = Eigen::Isometry3d::Identity();
  T_true.translation() = Eigen::Vector3d(-0.1, 1.07, 0.9);
  T_true.linear() =
      Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Isometry3d T_used = T_true * extrinsic_error(f, 3);
  EXPECT_NEAR((T_used.translation() - T_true.translation()).norm(), 0.005, 1e-12);
  EXPECT_NEAR(
      Eigen::AngleAxisd(T_true.linear().transpose() * T_used.linear()).angle() * 180.0 / M_PI, 1.0,
      1e-9);
  EXPECT_TRUE(extrinsic_error(FaultConfig{}, 3).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(FaultSeeds, CamerasAndBeltGetIndependentStreams) {
  FaultConfig f = parse_fault_spec("drop=0.3,belt=0.2");
  EXPECT_EQ(fault_seed(f, 7), 7u);
  f.seed = 3;
  EXPECT_EQ(fault_seed(f, 7), 3u);
  EXPECT_NE(camera_faults(f, 3, 0).seed, camera_faults(f, 3, 1).seed);
  EXPECT_NE(camera_faults(f, 3, 0).seed, belt_faults(f, 3).seed);
  EXPECT_EQ(camera_faults(f, 3, 0).latency_ns, 0);
  EXPECT_EQ(camera_faults(parse_fault_spec("latency=0.1"), 3, 0).latency_ns, 100'000'000);
  EXPECT_DOUBLE_EQ(belt_faults(f, 3).change, 0.2);
}

// the timed device faults of issue #29
TEST(TimedFaults, EveryTimedFaultParsesRoundTripsAndMapsToItsDecorator) {
  const FaultConfig f = parse_fault_spec(
      "kinect_stop=12.5/3,webcam_stop=20/1.5,gripper_silent=30/2,gripper_fault=40,"
      "encoder_glitch=50/-4000,belt_step=60/1.3,arm_link=70/0.5,safety_stop=80,drop=0.1");
  EXPECT_EQ(f.kinect_stop, (TimedFault{12.5, 3}));
  EXPECT_EQ(f.webcam_stop, (TimedFault{20, 1.5}));
  EXPECT_EQ(f.gripper_silent, (TimedFault{30, 2}));
  EXPECT_EQ(f.gripper_fault, (TimedFault{40, 0}));
  EXPECT_EQ(f.encoder_glitch, (TimedFault{50, -4000}));
  EXPECT_EQ(f.belt_step, (TimedFault{60, 1.3}));
  EXPECT_EQ(f.arm_link, (TimedFault{70, 0.5}));
  EXPECT_EQ(f.safety_stop, (TimedFault{80, 0}));
  EXPECT_TRUE(f.timed());
  EXPECT_TRUE(f.cameras());
  EXPECT_EQ(parse_fault_spec(to_spec(f)), f) << to_spec(f);
  // one alone: any() and the spec carry it
  const FaultConfig g = parse_fault_spec("safety_stop=0");
  EXPECT_TRUE(g.any());
  EXPECT_FALSE(g.cameras());
  EXPECT_EQ(to_spec(g), "safety_stop=0");
  EXPECT_FALSE(FaultConfig{}.timed());

  // the decorators' windows on the devices' clock [ns]
  const hal::CameraFaults k = camera_faults(f, 1, 0), w = camera_faults(f, 1, 1);
  EXPECT_EQ(k.stop_from_ns, 12'500'000'000);
  EXPECT_EQ(k.stop_until_ns, 15'500'000'000);
  EXPECT_EQ(w.stop_from_ns, 20'000'000'000);
  EXPECT_EQ(w.stop_until_ns, 21'500'000'000);
  EXPECT_EQ(camera_faults(FaultConfig{}, 1, 0).stop_from_ns, -1);
  const hal::GripperFaults gr = gripper_faults(f);
  EXPECT_EQ(gr.silent.from_ns, 30'000'000'000);
  EXPECT_EQ(gr.silent.until_ns, 32'000'000'000);
  EXPECT_EQ(gr.fault_at_ns, 40'000'000'000);
  const hal::ConveyorFaults c = conveyor_faults(f);
  EXPECT_EQ(c.glitch_at_ns, 50'000'000'000);
  EXPECT_EQ(c.glitch_counts, -4000);
  EXPECT_EQ(c.step_at_ns, 60'000'000'000);
  EXPECT_DOUBLE_EQ(c.step_factor, 1.3);
  const hal::JointLinkFaults j = arm_link_faults(f);
  EXPECT_EQ(j.lost.from_ns, 70'000'000'000);
  EXPECT_EQ(j.lost.until_ns, 70'500'000'000);
  EXPECT_FALSE(gripper_faults(FaultConfig{}).any());
  EXPECT_FALSE(conveyor_faults(FaultConfig{}).any());
  EXPECT_FALSE(arm_link_faults(FaultConfig{}).any());
}

TEST(TimedFaults, BadTimedFaultsAreRefusedNamingTheFaultAndItsRange) {
  struct Case {
    const char* spec;
    std::vector<const char*> expect;
  };
  const Case cases[] = {
      {"kinect_stop=12", {"kinect_stop", "kinect_stop=T/D"}},
      {"gripper_fault=12/3", {"gripper_fault", "gripper_fault=T"}},
      {"safety_stop=-1", {"safety_stop time", "[0, 86400] s"}},
      {"arm_link=5/0", {"arm_link duration", "> 0 s"}},
      {"arm_link=5/20", {"arm_link D", "[0, 10] s"}},
      {"gripper_silent=5/100", {"gripper_silent D", "[0, 60] s"}},
      {"encoder_glitch=5/0.5", {"encoder_glitch counts", "nonzero integer"}},
      {"encoder_glitch=5/2e6", {"encoder_glitch COUNTS", "counts"}},
      {"belt_step=5/3", {"belt_step FACTOR", "[0, 2]"}},
      {"belt_step=x/1", {"belt_step time", "needs a number"}},
      {"webcam_stop=1/2,webcam_stop=3/4", {"'webcam_stop' given twice"}},
      {"camera_stop=1/2", {"unknown fault 'camera_stop'", "kinect_stop", "safety_stop"}},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.spec);
    ASSERT_FALSE(e.empty()) << c.spec << " was accepted";
    EXPECT_NE(e.find("--faults"), std::string::npos) << e;
    for (const char* want : c.expect)
      EXPECT_NE(e.find(want), std::string::npos) << c.spec << ": " << e;
  }
}

TEST(TimedFaults, TheCellFileTakesThemAsMaps) {
  FaultConfig f;
  ASSERT_EQ(load_with_faults("  kinect_stop: {at_s: 12.5, duration_s: 3}\n"
                             "  gripper_fault: {at_s: 40}\n"
                             "  encoder_glitch: {at_s: 50, counts: -4000}\n"
                             "  belt_step: {at_s: 60, factor: 1.3}\n"
                             "  safety_stop: {at_s: 80}\n",
                             &f),
            "");
  EXPECT_EQ(f, parse_fault_spec("kinect_stop=12.5/3,gripper_fault=40,encoder_glitch=50/-4000,"
                                "belt_step=60/1.3,safety_stop=80"));
  std::string e = load_with_faults("  arm_link: {at_s: 5, duration_s: 30}\n");
  EXPECT_NE(e.find("faults.arm_link.duration_s"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 10]"), std::string::npos) << e;
  e = load_with_faults("  safety_stop: {at_s: 5, duration_s: 1}\n");
  EXPECT_NE(e.find("duration_s"), std::string::npos) << e;
  e = load_with_faults("  belt_step: 1.3\n");
  EXPECT_NE(e.find("belt_step"), std::string::npos) << e;
  EXPECT_NE(e.find("at_s"), std::string::npos) << e;
  e = load_with_faults("  encoder_glitch: {at_s: 5, counts: 0}\n");
  EXPECT_NE(e.find("nonzero integer"), std::string::npos) << e;
  e = load_with_faults("  gripper_silent: {duration_s: 2}\n");
  EXPECT_NE(e.find("at_s"), std::string::npos) << e;
}

}  // namespace
}  // namespace trackpick::model
