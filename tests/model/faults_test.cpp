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

}  // namespace
}  // namespace trackpick::model
