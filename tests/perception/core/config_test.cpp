#include "primscene/perception/core/config.h"
#include "primscene/perception/core/staging_dir.h"

#include <gtest/gtest.h>

#include <cmath>

#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

namespace primscene {
namespace {

TEST(ConfigReader, ReadsValuesAndKeepsDefaults) {
  ConfigReader r(YAML::Load("{a: 2.5, n: 3, flag: true, sub: {name: x}}"), "t.yaml");
  double a = 1, b = 7;
  int n = 0;
  bool flag = false;
  std::string name;
  r.Read("a", &a);
  r.Read("b", &b);
  r.Read("n", &n, 0, 10);
  r.Read("flag", &flag);
  ConfigReader sub = r.Child("sub");
  sub.Read("name", &name);
  r.Finish();
  EXPECT_EQ(a, 2.5);
  EXPECT_EQ(b, 7);  // absent: default kept
  EXPECT_EQ(n, 3);
  EXPECT_TRUE(flag);
  EXPECT_EQ(name, "x");
  // The resolved tree holds the defaults too.
  EXPECT_EQ(r.Resolved()["b"].as<double>(), 7);
  EXPECT_EQ(r.Resolved()["sub"]["name"].as<std::string>(), "x");
}

TEST(ConfigReader, ResolvedNumbersAreShortAndExact) {
  // Written as the shortest text that reads back as the same double: a rerun from the resolved
  // config gets bit-identical values, and a person reads 0.7, not 0.69999999999999996.
  const double third = 1.0 / 3.0, sum = 0.1 + 0.2;
  ConfigReader r(YAML::Load("{a: 0.7}"), "t.yaml");
  double a = 0, b = third, c = sum;
  std::vector<double> list = {0.05, third};
  r.Read("a", &a);
  r.Read("b", &b);
  r.Read("c", &c);
  r.Read("list", &list, 2);
  r.Finish();
  YAML::Emitter out;
  out << r.Resolved();
  const YAML::Node back = YAML::Load(out.c_str());
  EXPECT_EQ(back["a"].Scalar(), "0.7");
  EXPECT_EQ(back["list"][0].Scalar(), "0.05");
  EXPECT_EQ(back["b"].as<double>(), third);
  EXPECT_EQ(back["c"].as<double>(), sum);
  EXPECT_NE(back["c"].as<double>(), 0.3);
  EXPECT_EQ(back["list"][1].as<double>(), third);
}

TEST(ConfigReader, UnknownKeyNamesKeyAndFile) {
  ConfigReader r(YAML::Load("{sensor: {noise: {enabled: true, sigma_scael: 2}}}"), "cfg/x.yaml");
  bool enabled = false;
  ConfigReader noise = r.Child("sensor").Child("noise");
  noise.Read("enabled", &enabled);
  try {
    r.Finish();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor.noise.sigma_scael"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cfg/x.yaml"), std::string::npos) << e.what();
  }
}

TEST(ConfigReader, OutOfRangeAndWrongTypeAreErrors) {
  ConfigReader r(YAML::Load("{a: -1, b: abc, c: .nan, d: [1, 2]}"), "t.yaml");
  double a = 0, b = 0, c = 0;
  std::vector<double> d;
  EXPECT_THROW(r.Read("a", &a, 0.0, 1.0), ConfigError);
  EXPECT_THROW(r.Read("b", &b), ConfigError);
  EXPECT_THROW(r.Read("c", &c), ConfigError);
  EXPECT_THROW(r.Read("d", &d, 3), ConfigError);
  try {
    r.Read("a", &a, 0.0, 1.0);
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("a: -1 is out of range [0, 1]"), std::string::npos) << e.what();
  }
}

TEST(ConfigReader, SequencesOfMappings) {
  ConfigReader r(YAML::Load("{items: [{v: 1}, {v: 2, typo: 3}]}"), "t.yaml");
  ASSERT_EQ(r.SequenceSize("items"), 2u);
  for (size_t i = 0; i < 2; ++i) {
    ConfigReader item = r.Item("items", i);
    int v = 0;
    item.Read("v", &v);
    EXPECT_EQ(v, static_cast<int>(i) + 1);
  }
  try {
    r.Finish();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("items[1].typo"), std::string::npos) << e.what();
  }
}

TEST(ConfigOverride, DottedKeysCreateAndReplace) {
  YAML::Node doc = YAML::Load("{sensor: {noise: {enabled: true}}}");
  ApplyOverride(doc, "sensor.noise.enabled=false");
  ApplyOverride(doc, "trajectory.period_s=0.5");
  ApplyOverride(doc, "scene.pos=[1, 2, 3]");
  EXPECT_FALSE(doc["sensor"]["noise"]["enabled"].as<bool>());
  EXPECT_EQ(doc["trajectory"]["period_s"].as<double>(), 0.5);
  EXPECT_EQ(doc["scene"]["pos"].size(), 3u);
  EXPECT_THROW(ApplyOverride(doc, "novalue"), ConfigError);
  EXPECT_THROW(ApplyOverride(doc, "a..b=1"), ConfigError);
  EXPECT_THROW(ApplyOverride(doc, "sensor.noise.enabled.x=1"), ConfigError);  // enabled is a scalar
}

// A value that came from --set is named by its assignment: the file the message used to name
// may not hold the key at all (a sweep's --set perception.fit.ransac.min_radius_m=nan was reported
// as an error of the experiment's config file).
TEST(ConfigOverride, ErrorsNameTheSetThatGaveTheValue) {
  const auto path = std::filesystem::temp_directory_path() / "primscene_source.yaml";
  std::ofstream(path) << "fit: {radius: 0.5, band: 0.006}\nscene: {pos: [1, 2, 3]}\n";
  auto error_of = [&](const std::vector<std::string>& overrides, auto&& read) {
    try {
      ConfigReader r = OpenConfig(path.string(), overrides);
      read(r);
      r.Finish();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto read_fit = [](ConfigReader& r) {
    ConfigReader fit = r.Child("fit");
    double radius = 0, band = 0;
    fit.Read("radius", &radius, 0, 1);
    fit.Read("band", &band, 0, 1);
    std::vector<double> pos;
    r.Child("scene").Read("pos", &pos, 3);
  };
  const std::string file = path.string();
  // From the file: the file.
  EXPECT_EQ(error_of({"fit.band=2"}, [](ConfigReader& r) {
              double radius = 0;
              r.Child("fit").Read("radius", &radius, 0, 0.1);
            }),
            "fit.radius: 0.5 is out of range [0, 0.1] (" + file + ")");
  // A key the --set gave, out of range or of the wrong type: that --set.
  EXPECT_EQ(error_of({"fit.radius=nan"}, read_fit), "fit.radius: expected a number, got 'nan' (--set fit.radius=nan)");
  EXPECT_EQ(error_of({"fit.band=1", "fit.band=7"}, read_fit), "fit.band: 7 is out of range [0, 1] (--set fit.band=7)");
  // A --set of a whole mapping or list names that --set for the keys inside it.
  EXPECT_EQ(error_of({"fit={radius: 0.1, band: x}"}, read_fit),
            "fit.band: expected a number, got 'x' (--set fit={radius: 0.1, band: x})");
  EXPECT_EQ(error_of({"scene.pos=[1, 2]"}, read_fit), "scene.pos: expected 3 numbers, got 2 (--set scene.pos=[1, 2])");
  // An unknown section that a --set made is that --set's.
  EXPECT_EQ(error_of({"fit.band=0.01", "experiment.views=[9]"}, read_fit),
            "unknown key 'experiment' (--set experiment.views=[9])");
  // A key that only shares the start of the set one's name is not its.
  EXPECT_EQ(error_of({"fit.ra=0.1"}, read_fit), "unknown key 'fit.ra' (--set fit.ra=0.1)");
  EXPECT_EQ(error_of({"fit.ra=0.1"}, [](ConfigReader& r) {
              double radius = 0;
              r.Child("fit").Read("radius", &radius, 0, 0.1);
            }),
            "fit.radius: 0.5 is out of range [0, 0.1] (" + file + ")");
  // A check over several keys names the file and every --set over it.
  ConfigReader r = OpenConfig(file, {"fit.band=0.01", "seed=3"});
  EXPECT_EQ(r.Origin(), file + " with --set fit.band=0.01 --set seed=3");
  EXPECT_EQ(OpenConfig(file, {}).Origin(), file);
  EXPECT_EQ(OpenConfig("", {"seed=3"}).Source("seed"), "--set seed=3");
  EXPECT_EQ(OpenConfig("", {"seed=3"}).Source("fit.band"), "built-in defaults");
  std::filesystem::remove(path);
}

TEST(ConfigFile, MissingAndMalformedFilesNameTheFile) {
  EXPECT_THROW(LoadYamlFile("/nonexistent/x.yaml"), ConfigError);
  const auto path = std::filesystem::temp_directory_path() / "primscene_malformed.yaml";
  std::ofstream(path) << "a: [1, 2\nb: {";
  try {
    LoadYamlFile(path.string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  // A folder given for the file: named (it read "basic_filebuf::underflow error reading the file: Is
  // a directory").
  const auto folder = std::filesystem::temp_directory_path() / "primscene_config_folder";
  std::filesystem::create_directories(folder);
  try {
    LoadYamlFile(folder.string());
    FAIL() << "a folder was read as a config";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), folder.string() + ": a folder, not a YAML file");
  }
  std::filesystem::remove_all(folder);
}

// A key given twice in one mapping: yaml-cpp keeps both and a lookup takes the first, so the
// second value (here the one a sweep meant to set) was dropped without a word.
TEST(ConfigFile, RepeatedKeysNameTheFileLineAndKey) {
  const auto path = std::filesystem::temp_directory_path() / "primscene_repeated.yaml";
  auto error_for = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      LoadYamlFile(path.string());
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string nested = error_for(
      "perception:\n  fit:\n    ransac:\n      distance_threshold_m: 0.006\n      distance_threshold_m: 0.5\n");
  EXPECT_NE(nested.find(path.string()), std::string::npos) << nested;
  EXPECT_NE(nested.find("line 5"), std::string::npos) << nested;
  EXPECT_NE(nested.find("'perception.fit.ransac.distance_threshold_m' is given twice (first at line 4)"),
            std::string::npos)
      << nested;
  const std::string top = error_for("seed: 1\nscene: {model: a.xml}\nseed: 2\n");
  EXPECT_NE(top.find("line 3: key 'seed' is given twice (first at line 1)"), std::string::npos) << top;
  const std::string in_list = error_for("trajectory:\n  keyframes:\n    - {view: 0}\n    - {view: 1, view: 2}\n");
  EXPECT_NE(in_list.find("'trajectory.keyframes[1].view' is given twice"), std::string::npos) << in_list;
  // The same key in different mappings, or in different list entries, is no repetition.
  EXPECT_EQ(error_for("a: {x: 1}\nb: {x: 2}\nc: [{x: 1}, {x: 2}]\n"), "");
  std::filesystem::remove(path);

  YAML::Node doc = YAML::Load("{scene: {}}");
  try {
    ApplyOverride(doc, "scene.pos={x: 1, x: 2}");
    FAIL() << "a --set value with a repeated key was taken";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--set scene.pos: line 1: key 'scene.pos.x' is given twice"),
              std::string::npos)
        << e.what();
  }
}

// ParseNumber takes a whole word only: a reader that stops at the first bad character would take
// "abc" as 0 and "1.5x" as 1.5.
// A result file whose writes fail (here /dev/full: every write is "no space left") is an error
// naming it, not a truncated file that the staging folder's Commit() would publish.
TEST(ResultFiles, FailedWritesAreErrorsNamingTheFile) {
  ASSERT_TRUE(std::filesystem::exists("/dev/full"));
  const std::string big(1 << 16, 'x');  // beyond any stream buffer
  try {
    WriteTextFile("/dev/full", big);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write /dev/full"), std::string::npos) << e.what();
  }
  std::ofstream csv("/dev/full");
  csv << "a,b\n1,2\n";  // buffered: the failure shows when the stream is closed
  EXPECT_THROW(FinishFile(csv, "/dev/full"), std::runtime_error);
  const std::string ok = (std::filesystem::temp_directory_path() / "primscene_result_file.txt").string();
  WriteTextFile(ok, "written whole\n");
  std::ifstream in(ok);
  std::string line;
  EXPECT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "written whole");
  std::filesystem::remove(ok);
}

// Keys holding the paths' own characters are refused ("neck_yaw[x]" crashed the path walk, exit
// 134; "a.b" read as a under b), and so is a --set of a list's item (`keyframes[0].neck=...` made
// a key "keyframes[0]" that nothing read, and the override was dropped without a word).
TEST(ConfigFile, KeysHoldNoPathCharactersAndSetTakesNoListItems) {
  const auto path = std::filesystem::temp_directory_path() / "primscene_config_keys.yaml";
  for (const auto& [text, message] : std::vector<std::pair<std::string, std::string>>{
           {"trajectory:\n  fixed_joints_deg: {neck_yaw: 5, \"neck_yaw[x]\": 1}\n",
            "line 2: key 'trajectory.fixed_joints_deg.neck_yaw[x]' holds '.', '[' or ']'"},
           {"a.b: 1\n", "line 1: key 'a.b' holds '.', '[' or ']'"}}) {
    std::ofstream(path) << text;
    try {
      OpenConfig(path.string(), {});
      ADD_FAILURE() << text;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  std::ofstream(path) << "trajectory:\n  keyframes:\n    - {view: 0, neck: [0, 0, 0]}\n";
  try {
    OpenConfig(path.string(), {"trajectory.keyframes[0].neck=[0,10,0]"});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--set trajectory.keyframes[0].neck: a list's item cannot be set with --set"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(OpenConfig(path.string(), {"trajectory.keyframes=[{view: 0, neck: [0, 10, 0]}]"}));
  std::filesystem::remove(path);
}

// perception.seed follows the top-level seed unless given: the resolved config leaves it out, so
// a written config.yaml run with --set seed=2 moves the fits' draws with the noise's.
TEST(ConfigReader, OmitFromResolvedKeepsADerivedDefaultDerived) {
  for (const bool given : {false, true}) {
    ConfigReader r(YAML::Load(given ? "{seed: 3, perception: {seed: 7}}" : "{seed: 3, perception: {}}"), "c.yaml");
    int seed = 1, perception_seed = 0;
    r.Read("seed", &seed);
    perception_seed = seed;
    ConfigReader p = r.Child("perception");
    p.Read("seed", &perception_seed);
    r.OmitFromResolved("perception.seed");
    r.Finish();
    EXPECT_EQ(perception_seed, given ? 7 : 3);
    EXPECT_EQ(static_cast<bool>(r.Resolved()["perception"]["seed"]), given);
    EXPECT_EQ(r.Resolved()["seed"].as<int>(), 3);
  }
}

// A staging folder that a process no longer running left beside the target (killed or interrupted
// before its destructor ran) is removed when the next result for that target is staged; a running
// process's (pid 1 here) is not touched.
TEST(ResultFiles, StagingFoldersOfDeadProcessesAreRemoved) {
  const auto parent = std::filesystem::temp_directory_path() / "primscene_staging_test";
  std::filesystem::remove_all(parent);
  std::filesystem::create_directories(parent / ".res.partial-999999999");  // beyond any pid_max
  std::ofstream(parent / ".res.partial-999999999" / "frame.png") << "half a result";
  std::filesystem::create_directories(parent / ".res.partial-1");
  std::filesystem::create_directories(parent / ".other.partial-999999999");
  {
    StagingDir dir((parent / "res").string());
    EXPECT_FALSE(std::filesystem::exists(parent / ".res.partial-999999999"));
    EXPECT_TRUE(std::filesystem::exists(parent / ".res.partial-1")) << "a live process's";
    EXPECT_TRUE(std::filesystem::exists(parent / ".other.partial-999999999")) << "another target's";
    EXPECT_TRUE(std::filesystem::exists(dir.path()));
  }
  std::filesystem::remove_all(parent);
}

TEST(ParseNumber, TakesAWholeNumberOnly) {
  double v = -1;
  EXPECT_TRUE(ParseNumber("1.5", &v));
  EXPECT_EQ(v, 1.5);
  EXPECT_TRUE(ParseNumber("-2e-3", &v));
  EXPECT_EQ(v, -2e-3);
  EXPECT_TRUE(ParseNumber("nan", &v));
  EXPECT_TRUE(std::isnan(v));
  v = 7;
  for (const char* bad : {"", "abc", "1.5x", " 1", "1 "}) {
    EXPECT_FALSE(ParseNumber(bad, &v)) << "'" << bad << "'";
    EXPECT_EQ(v, 7) << "unchanged on failure";
  }
}

}  // namespace
}  // namespace primscene
