#include "test_support.hpp"

#include <cmath>
#include <map>
#include <sstream>

namespace mtk {
namespace {

using test::run_mtk;
using test::sample;
using test::temp_dir;
namespace fs = std::filesystem;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(Cli, ConvertsTheCmuSampleAndDescribesTheResult) {
  fs::path out = temp_dir() / "out.bvh";
  auto r = run_mtk({"convert", sample("01_01.amc").string(), out.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  auto info = run_mtk({"info", out.string()});
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_TRUE(contains(info.out, "frames:      2751")) << info.out;
  EXPECT_TRUE(contains(info.out, "frame rate:  120 fps"));
  EXPECT_TRUE(contains(info.out, "joints:      31"));
  EXPECT_TRUE(contains(info.out, "bounds:"));
}

TEST(Cli, InfoJsonIsOneObject) {
  auto r = run_mtk({"info", "--json", sample("07_01.amc").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.front(), '{');
  EXPECT_TRUE(contains(r.out, "\"frames\":316"));
  EXPECT_TRUE(contains(r.out, "\"format\":\"amc\""));
}

TEST(Cli, BadInputExitsTwoNamingTheFileAndWritesNothing) {
  fs::path dir = temp_dir();
  test::write_file(dir / "broken.bvh", "HIERARCHY\nROOT a\n{\n  OFFSET 0 0 x\n");
  test::write_file(dir / "existing.csv", "keep me");
  auto r = run_mtk({"convert", (dir / "broken.bvh").string(), (dir / "existing.csv").string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "broken.bvh:4:14: expected OFFSET value (a number), found 'x' [bvh]")) << r.err;
  EXPECT_EQ(test::read_file(dir / "existing.csv"), "keep me");
  auto listing = fs::directory_iterator(dir);
  EXPECT_EQ(std::distance(listing, fs::directory_iterator()), 2) << "a temporary file was left behind";
  auto missing = run_mtk({"info", (dir / "nope.bvh").string()});
  EXPECT_EQ(missing.status, 2);
  EXPECT_TRUE(contains(missing.err, "nope.bvh: cannot open: No such file or directory"));
}

TEST(Cli, UsageErrorsExitOne) {
  fs::path out = temp_dir() / "x.bvh";
  auto no_args = run_mtk({"convert"});
  EXPECT_EQ(no_args.status, 1);
  auto bad_to = run_mtk({"convert", sample("09_06.bvh").string(), out.string(), "--to", "c3d"});
  EXPECT_EQ(bad_to.status, 1);
  EXPECT_TRUE(contains(bad_to.err, "no exporter named 'c3d'")) << bad_to.err;
  auto bad_opt = run_mtk({"convert", sample("09_06.bvh").string(), out.string(), "--opt", "precison=3"});
  EXPECT_EQ(bad_opt.status, 1);
  EXPECT_TRUE(contains(bad_opt.err, "no plugin here takes option 'precison'")) << bad_opt.err;
  auto bad_value = run_mtk({"convert", sample("09_06.bvh").string(), out.string(), "--opt", "precision=many"});
  EXPECT_EQ(bad_value.status, 1);
  auto skeleton_for_bvh = run_mtk({"convert", sample("09_06.bvh").string(), out.string(), "--skeleton", sample("07.asf").string()});
  EXPECT_EQ(skeleton_for_bvh.status, 1);
  EXPECT_TRUE(contains(skeleton_for_bvh.err, "--skeleton applies to formats with a separate skeleton file"));
  auto unknown_ext = run_mtk({"convert", sample("09_06.bvh").string(), (temp_dir() / "x.xyz").string()});
  EXPECT_EQ(unknown_ext.status, 1);
  EXPECT_TRUE(contains(unknown_ext.err, "no exporter for extension .xyz"));
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, OptionsReachTheRightPlugin) {
  fs::path dir = temp_dir();
  auto r = run_mtk({"convert", sample("09_06.bvh").string(), (dir / "a.bvh").string(), "--opt", "precision=2", "--opt", "in.unit=cm"});
  ASSERT_EQ(r.status, 0) << r.err;
  std::string text = test::read_file(dir / "a.bvh");
  EXPECT_TRUE(contains(text, "OFFSET 0.00 20.69 -0.73")) << text.substr(0, 300);
  auto explicit_skeleton =
      run_mtk({"convert", sample("07_01.amc").string(), (dir / "b.csv").string(), "--skeleton", sample("07.asf").string()});
  EXPECT_EQ(explicit_skeleton.status, 0) << explicit_skeleton.err;
  EXPECT_TRUE(fs::exists(dir / "b_hierarchy.csv"));
}

TEST(Cli, AnOptionBothSidesTakeMustSayWhichSide) {
  // bvh's unit is the file's, csv's the one written: sent to both, it wrote centimetres
  // labelled as metres.
  fs::path dir = temp_dir();
  for (const char* value : {"unit=m", "unit=source", "fps=10"}) {
    const std::string out = (dir / (std::string(value).find("fps") == 0 ? "a.gif" : "a.csv")).string();
    auto r = run_mtk({"convert", sample("09_06.bvh").string(), out, "--opt", value});
    EXPECT_EQ(r.status, 1) << value << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "is an option of both the bvh importer")) << r.err;
    EXPECT_TRUE(contains(r.err, std::string("--opt in.") + value + " or --opt out." + value)) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // Said, it means what it says: metres in the CSV are the centimetre BVH's over 100.
  auto r = run_mtk({"convert", sample("09_06.bvh").string(), (dir / "m.csv").string(), "--opt", "in.unit=cm", "--opt", "out.unit=m"});
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_mtk({"convert", sample("09_06.bvh").string(), (dir / "cm.csv").string(), "--opt", "in.unit=cm", "--opt", "out.unit=source"});
  ASSERT_EQ(r.status, 0) << r.err;
  auto second_row_value = [](const std::string& text) {
    std::istringstream lines(text);
    std::string header, row;
    std::getline(lines, header);
    std::getline(lines, row);
    std::istringstream cells(row);
    std::string cell;
    std::getline(cells, cell, ',');  // time
    std::getline(cells, cell, ',');
    return std::stod(cell);
  };
  const double metres = second_row_value(test::read_file(dir / "m.csv")), centimetres = second_row_value(test::read_file(dir / "cm.csv"));
  EXPECT_NEAR(metres * 100, centimetres, 1e-3) << metres << " vs " << centimetres;
  EXPECT_GT(std::abs(centimetres), 1e-3);
  // An option only one side takes needs no prefix.
  ASSERT_EQ(run_mtk({"convert", sample("09_06.bvh").string(), (dir / "w.exr").string()}).status, 0);
  r = run_mtk({"convert", (dir / "w.exr").string(), (dir / "w.csv").string(), "--opt", "unit=m"});
  EXPECT_EQ(r.status, 0) << r.err;
}

TEST(Cli, JobsBeyondTheCoresAreCappedWithANote) {
  fs::path in = temp_dir(), out = temp_dir() / "converted";
  for (const char* name : {"a.bvh", "b.bvh", "c.bvh", "d.bvh"}) fs::copy_file(sample("09_06.bvh"), in / name);
  auto r = run_mtk({"convert", in.string(), out.string(), "--to", "bvh", "-j", "100", "--timings"}, "MTK_THREADS=2");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "-j 100: 2 workers, one per core mtk may use (MTK_THREADS=100 allows more)")) << r.err;
  EXPECT_TRUE(contains(r.err, ", 2 jobs")) << r.err;
  // Asked for, more run.
  r = run_mtk({"convert", in.string(), (out.string() + "2"), "--to", "bvh", "-j", "3", "--timings"}, "MTK_THREADS=3");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, ", 3 jobs")) << r.err;
  EXPECT_FALSE(contains(r.err, "note: -j")) << r.err;
}

TEST(Cli, FolderConversionGoesOnPastFailuresAndSummarises) {
  fs::path in = temp_dir(), out = temp_dir() / "converted";
  fs::create_directories(in / "walks");
  fs::copy_file(sample("07.asf"), in / "walks" / "07.asf");
  fs::copy_file(sample("07_01.amc"), in / "walks" / "07_01.amc");
  fs::copy_file(sample("09_06.bvh"), in / "09_06.bvh");
  test::write_file(in / "bad.bvh", "HIERARCHY\nROOT a\n");
  auto r = run_mtk({"convert", in.string(), out.string(), "--to", "bvh", "-j", "2"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "converted 2 of 3 files")) << r.err;
  EXPECT_TRUE(contains(r.err, "bad.bvh:3:1: file ends inside the HIERARCHY section (expected '{')")) << r.err;
  EXPECT_TRUE(fs::exists(out / "walks" / "07_01.bvh"));
  EXPECT_TRUE(fs::exists(out / "09_06.bvh"));
  EXPECT_FALSE(fs::exists(out / "bad.bvh"));
  EXPECT_FALSE(fs::exists(out / "walks" / "07.bvh")) << "skeleton files are not motion";
  auto needs_to = run_mtk({"convert", in.string(), out.string()});
  EXPECT_EQ(needs_to.status, 1);
}

// The phase lines of --timings: name -> milliseconds ("  read (amc)   12.3 ms  40.1 %   ...").
std::map<std::string, double> timing_phases(const std::string& err) {
  std::map<std::string, double> phases;
  std::istringstream lines(err.substr(std::min(err.size(), err.find("mtk: timings"))));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    const std::size_t ms = line.find(" ms");
    if (line.rfind("  ", 0) != 0 || ms == std::string::npos) break;
    const std::size_t number = line.find_last_of(' ', ms - 1);
    std::string name = line.substr(2, number - 2);
    name.erase(name.find_last_not_of(' ') + 1);
    phases[name] = std::stod(line.substr(number + 1, ms - number - 1));
  }
  return phases;
}

TEST(Cli, TimingsShowWhereAConversionsTimeWent) {
  const fs::path out = temp_dir() / "out.bvh";
  auto r = run_mtk({"convert", sample("01_01.amc").string(), out.string(), "--filter", "lowpass:cutoff=6", "--timings"});
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(out));
  const std::map<std::string, double> phases = timing_phases(r.err);
  for (const char* phase : {"load plugins", "open", "read (amc)", "filter lowpass", "write (bvh)", "commit", "total"})
    EXPECT_TRUE(phases.count(phase)) << phase << "\n" << r.err;
  // The phases account for the run: together within the total, and most of it.
  double sum = 0;
  for (const auto& [name, ms] : phases)
    if (name != "total") sum += ms;
  EXPECT_LE(sum, phases.at("total") + 0.5) << r.err;
  EXPECT_GE(sum, 0.9 * phases.at("total")) << r.err;
  EXPECT_TRUE(contains(r.err, "frames")) << r.err;
  EXPECT_TRUE(contains(r.err, "x the input")) << r.err;
  // info names its own phases; without the flag nothing is printed.
  auto info = run_mtk({"info", sample("09_06.bvh").string(), "--timings"});
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_TRUE(timing_phases(info.err).count("read (bvh)")) << info.err;
  EXPECT_TRUE(contains(info.out, "frames:")) << "the description still goes to standard output";
  auto quiet = run_mtk({"convert", sample("09_06.bvh").string(), (temp_dir() / "b.bvh").string()});
  EXPECT_FALSE(contains(quiet.err, "timings")) << quiet.err;
}

TEST(Cli, PluginsListsBuiltinsAndOutsidePluginsAndRefusals) {
  auto r = run_mtk({"plugins"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* name :
       {"  bvh  [.bvh]", "  amc  [.amc]", "  asf  [.asf]", "  csv  [.csv]", "from built-in", "--opt precision=<int> (default 6)",
        "filters:", "  lowpass  ", "--opt cutoff=<number>", "  retarget  ", "  mirror  ", "  resample  "})
    EXPECT_TRUE(contains(r.out, name)) << name;
  auto with = run_mtk({"plugins"}, std::string("MTK_PLUGIN_PATH=") + MTK_TEST_PLUGIN_DIR);
  ASSERT_EQ(with.status, 0) << with.err;
  EXPECT_TRUE(contains(with.out, "joint-list  [.joints]"));
  EXPECT_TRUE(contains(with.out, "good_plugin.so (good 2.3.4)"));
  EXPECT_TRUE(contains(with.out, "refused:"));
  EXPECT_TRUE(contains(with.out, "wrong_abi_plugin.so: plugin ABI version " + std::to_string(MTK_PLUGIN_ABI_VERSION + 41) +
                                     ", this mtk needs " + std::to_string(MTK_PLUGIN_ABI_VERSION)));
  EXPECT_TRUE(contains(with.err, "plugin refused:"));
  // The outside exporter works end to end, and the built-ins are untouched.
  fs::path out = temp_dir() / "names.joints";
  auto used = run_mtk({"--plugin-path", MTK_TEST_PLUGIN_DIR, "convert", sample("09_06.bvh").string(), out.string()});
  ASSERT_EQ(used.status, 0) << used.err;
  EXPECT_EQ(test::read_file(out).substr(0, 12), "hip\nabdomen\n");
}

TEST(Cli, FiltersRunInOrderInConvertAndFilter) {
  fs::path dir = temp_dir();
  auto r = run_mtk({"filter", sample("01_01.amc").string(), (dir / "rig.bvh").string(), "--filter", "resample:fps=30", "--filter",
                    "retarget:map=cmu-asf", "--filter", "lowpass:cutoff=6,order=2"});
  ASSERT_EQ(r.status, 0) << r.err;
  auto info = run_mtk({"info", "--json", (dir / "rig.bvh").string()});
  EXPECT_TRUE(contains(info.out, "\"joints\":19")) << info.out;
  EXPECT_TRUE(contains(info.out, "\"frames\":688"));
  EXPECT_TRUE(contains(info.out, "\"frame_rate\":30"));
  auto unknown = run_mtk({"convert", sample("07_01.amc").string(), (dir / "x.bvh").string(), "--filter", "blur:radius=2"});
  EXPECT_EQ(unknown.status, 1);
  EXPECT_TRUE(contains(unknown.err, "no filter named 'blur'")) << unknown.err;
  auto bad_key = run_mtk({"convert", sample("07_01.amc").string(), (dir / "x.bvh").string(), "--filter", "lowpass:cutof=6"});
  EXPECT_EQ(bad_key.status, 1);
  EXPECT_TRUE(contains(bad_key.err, "unknown option 'cutof' for filter lowpass")) << bad_key.err;
  auto nyquist = run_mtk({"convert", sample("07_01.amc").string(), (dir / "x.bvh").string(), "--filter", "lowpass:cutoff=90"});
  EXPECT_EQ(nyquist.status, 1);
  EXPECT_TRUE(contains(nyquist.err, "Nyquist")) << nyquist.err;
  auto none = run_mtk({"filter", sample("07_01.amc").string(), (dir / "x.bvh").string()});
  EXPECT_EQ(none.status, 1);
  EXPECT_FALSE(fs::exists(dir / "x.bvh"));
}

TEST(Cli, BenchImportPrintsOneJsonLine) {
  auto r = run_mtk({"bench", "import", sample("09_06.bvh").string(), "--repeat", "1"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* key : {"\"bytes\":189583", "\"frames\":142", "\"mb_per_s\":", "\"frames_per_s\":", "\"peak_memory_bytes\":",
                          "\"assimp\":{\"seconds\":", "\"from_chars_scan\":"})
    EXPECT_TRUE(contains(r.out, key)) << key << " in " << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1);
}

TEST(Cli, BenchFilterPrintsALinePerFilterAgainstBvhImport) {
  auto r =
      run_mtk({"bench", "filter", sample("07_01.amc").string(), "--filter", "resample:fps=30", "--filter", "root-motion", "--repeat", "1"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2) << r.out;
  for (const char* key : {"\"filter\":\"resample:fps=30\"", "\"frames\":316,\"joints\":31,\"frames_out\":79", "\"filter\":\"root-motion\"",
                          "\"frames_out\":316", "\"bvh_import\":{\"seconds\":", "\"frames_per_s_vs_bvh_import\":"})
    EXPECT_TRUE(contains(r.out, key)) << key << " in " << r.out;
  auto none = run_mtk({"bench", "filter", sample("07_01.amc").string()});
  EXPECT_EQ(none.status, 1);
  EXPECT_TRUE(contains(none.err, "needs at least one --filter")) << none.err;
}

}  // namespace
}  // namespace mtk

namespace mtk {
namespace {

TEST(Cli, MistypedNamesGetTheClosestRealOne) {
  const std::string in = test::sample("09_06.bvh").string(), out = (test::temp_dir() / "x.bvh").string();
  auto r = test::run_mtk({"convrt", in, out});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("'convrt' is no command; did you mean 'convert'?"), std::string::npos) << r.err;
  r = test::run_mtk({"convert", in, out, "--filtr", "lowpass"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("did you mean '--filter'?"), std::string::npos) << r.err;
  r = test::run_mtk({"convert", in, out, "--filter", "lowpas"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no filter named 'lowpas'; did you mean 'lowpass'?"), std::string::npos) << r.err;
  r = test::run_mtk({"convert", in, out, "--opt", "cutoff=6"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--filter lowpass:cutoff=6"), std::string::npos) << "a filter's option says how to give it: " << r.err;
  r = test::run_mtk({"zzzzzz"});
  EXPECT_EQ(r.err.find("did you mean"), std::string::npos) << "nothing close, no guess: " << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Cli, InfoListsJointsForWritingAMap) {
  auto r = test::run_mtk({"info", test::sample("09_06.bvh").string(), "--joints"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("  lShin  lThigh  (0.0000, -36.8199, 0.7315)  rz rx ry\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  hip  -  (0.0000, 0.0000, 0.0000)  tx ty tz rz ry rx\n"), std::string::npos) << r.out;
  r = test::run_mtk({"info", test::sample("09_06.bvh").string(), "--joints", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find(R"({"name":"abdomen","parent":"hip","offset":[0,20.6881,-0.73152],"channels":"rz rx ry"})"), std::string::npos)
      << r.out;
}

// Every command that reads takes several inputs, folders and patterns mtk expands itself.
TEST(Cli, SeveralInputsFoldersAndQuotedPatternsWorkForEveryCommandThatReads) {
  const fs::path dir = temp_dir();
  fs::create_directories(dir / "mocap" / "07");
  fs::copy_file(sample("07_01.amc"), dir / "mocap" / "07" / "07_01.amc");
  fs::copy_file(sample("07.asf"), dir / "mocap" / "07" / "07.asf");
  fs::copy_file(sample("09_06.bvh"), dir / "mocap" / "09_06.bvh");
  auto r = run_mtk({"convert", sample("07_01.amc").string(), sample("09_06.bvh").string(), (dir / "two").string(), "--to", "bvh"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "two" / "07_01.bvh"));
  EXPECT_TRUE(fs::exists(dir / "two" / "09_06.bvh"));
  // Quoted, so the shell leaves it: mtk expands it and keeps the tree below its fixed part.
  r = run_mtk({"convert", (dir / "mocap" / "**" / "*.amc").string(), (dir / "tree").string(), "--to", "bvh"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "tree" / "07" / "07_01.bvh"));
  EXPECT_FALSE(fs::exists(dir / "tree" / "09_06.bvh")) << "the pattern names .amc files only";
  r = run_mtk({"info", (dir / "two" / "*.bvh").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "frames:      316")) << r.out;
  EXPECT_TRUE(contains(r.out, "frames:      142")) << r.out;
  r = run_mtk({"info", "--json", (dir / "mocap").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2) << "one JSON object per line: " << r.out;
  // One bad file among many: the others are described, the error names it, the status says so.
  r = run_mtk({"info", sample("09_06.bvh").string(), (dir / "nope.bvh").string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.out, "frames:      142")) << r.out;
  EXPECT_TRUE(contains(r.err, "nope.bvh: cannot open: No such file or directory")) << r.err;
  r = run_mtk({"render", (dir / "mocap").string(), "-o", (dir / "grid.svg").string(), "--frames", "0,60"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "grid.svg"));
  r = run_mtk({"convert", (dir / "mocap" / "*.fbx").string(), (dir / "none").string(), "--to", "bvh"});
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "no motion files match")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "none"));
}

// Synthesizers' and tasks' options are flags with help in the style of every command.
TEST(Cli, SynthesizerAndTaskOptionsAreFlagsWithHelpBuiltFromTheirSpecs) {
  auto r = run_mtk({"synth", "vrnn", "--help"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* flag : {"--frames", "--smooth NUMBER", "--model PATH", "--temperature", "--keep-prime", "Options:"})
    EXPECT_TRUE(contains(r.out, flag)) << flag << " missing from\n" << r.out;
  r = run_mtk({"train", "vrnn", "--help"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* flag : {"--data PATH", "--kl-weight,--kl_weight NUMBER", "--preset cmu|paper=cmu", "Options:"})
    EXPECT_TRUE(contains(r.out, flag)) << flag << " missing from\n" << r.out;
  const fs::path out = temp_dir() / "gen" / "deeper" / "walk.bvh";  // its folders are made
  r = run_mtk({"synth", "vrnn", "--frames", "12", "--smooth", "0", "-o", out.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  auto info = run_mtk({"info", out.string()});
  EXPECT_TRUE(contains(info.out, "frames:      12")) << info.out;
  r = run_mtk({"synth", "vrnn", "--frames", "12", "-o", out.string(), "-q"});  // a global flag after the synthesizer
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  r = run_mtk({"train", "vrnnn"});
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "did you mean 'vrnn'?")) << r.err;
  r = run_mtk({"synth", "vrnn", "--smoth", "3"});
  EXPECT_TRUE(contains(r.err, "did you mean '--smooth'?")) << r.err;
}

// Option keys are spelled with '_' (as Python keywords are); the 0.1 spellings still work.
TEST(Cli, OldOptionSpellingsWorkWithAWarning) {
  const fs::path out = temp_dir() / "x.bvh";
  auto r = run_mtk({"convert", sample("09_06.bvh").string(), out.string(), "--opt", "rotation-order=ZXY"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "option 'rotation-order' of exporter bvh is spelled 'rotation_order' now")) << r.err;
  EXPECT_TRUE(contains(test::read_file(out), "Zrotation Xrotation Yrotation"));
  r = run_mtk({"convert", sample("09_06.bvh").string(), out.string(), "--opt", "rotation_order=XYZ"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(contains(r.err, "warning")) << r.err;
}

}  // namespace
}  // namespace mtk
