#include <mtk/plugin/builtins.hpp>
#include <mtk/plugin/input.hpp>
#include <mtk/plugin/registry.hpp>

#include "test_support.hpp"

#include <stdexcept>

#include <unistd.h>

namespace mtk {
namespace {

const std::filesystem::path plugin_dir = MTK_TEST_PLUGIN_DIR;

class Thrower final : public Importer {
 public:
  Thrower() : Importer(PluginInfo{"thrower", "throws std::runtime_error", {"thr"}, {}}) {}
  Clip read(const ImportContext&) const override { throw std::runtime_error("boom"); }
};

class Sniffer final : public Importer {
 public:
  Sniffer() : Importer(PluginInfo{"sniffer", "recognises MAGIC", {"snf"}, {}}) {}
  bool can_read(std::string_view head) const override { return head.substr(0, 5) == "MAGIC"; }
  Clip read(const ImportContext&) const override {
    Clip c;
    c.skeleton.joints = {Joint{"root"}};
    c.motion = Motion(1, 1, 30, {});
    return c;
  }
};

const MtkPluginEntry& local_entry() {
  static const MtkPluginEntry entry{MTK_PLUGIN_ABI_VERSION, "local", "1.0", [](Registry& r) {
                                      r.add(std::make_shared<Thrower>());
                                      r.add(std::make_shared<Sniffer>());
                                    }};
  return entry;
}

namespace fs = std::filesystem;

// One listing of a corpus, for mtk convert DIR, the Python module and the VRNN's data.
TEST(Registry, MotionFilesAreTheMotionImportersFilesSortedAndAFailedListingIsAnError) {
  const fs::path root = test::temp_dir() / "corpus";
  fs::create_directories(root / "b" / "deeper");
  for (const char* name : {"b/deeper/02_01.amc", "a.BVH", "notes.txt", "01.asf", "b/walk.bvh"}) test::write_file(root / name, "x");
  fs::create_symlink(root / "gone.bvh", root / "dangling.bvh");
  const auto files = motion_files(test::registry(), root);
  const std::vector<fs::path> expected = {root / "a.BVH", root / "b/deeper/02_01.amc", root / "b/walk.bvh"};
  EXPECT_EQ(files, expected);  // no skeleton-only ASF, no text, no dangling link
  const std::vector<fs::path> amc_only = {root / "b/deeper/02_01.amc"};
  EXPECT_EQ(motion_files(test::registry(), root, "amc"), amc_only);
  const Error e = test::error_of([&] { motion_files(test::registry(), root / "missing"); });
  EXPECT_EQ(e.code(), ErrorCode::io);
  EXPECT_NE(std::string(e.what()).find("missing: cannot list the folder"), std::string::npos) << e.what();
}

// What every command, the Python module and the VRNN's data loader are given as input.
TEST(Registry, InputsExpandFoldersAndPatternsKeepingWhereEachFileSits) {
  const fs::path root = test::temp_dir() / "mocap";
  fs::create_directories(root / "07" / "deep");
  for (const char* name : {"top.amc", "07/07_01.amc", "07/deep/07_02.amc", "07/07.asf", "07/.hidden.amc", "07/walk.bvh", "notes.txt"})
    test::write_file(root / name, "x");
  auto relatives = [](const std::vector<InputFile>& files) {
    std::vector<std::string> out;
    for (const auto& f : files) out.push_back(f.relative.generic_string());
    return out;
  };
  InputSpec spec;
  spec.paths = {(root / "**" / "*.amc").string()};  // '**' may stand for no folder, or any depth
  EXPECT_EQ(relatives(expand_inputs(test::registry(), spec)), (std::vector<std::string>{"07/07_01.amc", "07/deep/07_02.amc", "top.amc"}));
  spec.paths = {(root / "0?" / "*").string()};  // '*' takes motion files only, and no hidden ones
  EXPECT_EQ(relatives(expand_inputs(test::registry(), spec)), (std::vector<std::string>{"07/07_01.amc", "07/walk.bvh"}));
  spec.paths = {(root / "07").string(), (root / "top.amc").string(), (root / "notes.txt").string()};
  EXPECT_EQ(relatives(expand_inputs(test::registry(), spec)),
            (std::vector<std::string>{".hidden.amc", "07_01.amc", "deep/07_02.amc", "walk.bvh", "top.amc", "notes.txt"}))
      << "a folder's files sit below it (as mtk::motion_files lists them); a file named itself is taken whatever it is";
  EXPECT_TRUE(names_many(spec));
  spec.paths = {(root / "top.amc").string()};
  EXPECT_FALSE(names_many(spec));
  spec.paths = {(root / "*.fbx").string()};
  Error e = test::error_of([&] { expand_inputs(test::registry(), spec); });
  EXPECT_EQ(e.code(), ErrorCode::usage);
  EXPECT_NE(std::string(e.what()).find("no motion files match '" + (root / "*.fbx").string() + "'"), std::string::npos) << e.what();
  spec.paths = {(root / "missing.bvh").string()};
  e = test::error_of([&] { expand_inputs(test::registry(), spec); });
  EXPECT_EQ(std::string(e.what()), (root / "missing.bvh").string() + ": cannot open: No such file or directory");
}

TEST(Registry, PluginExceptionsBecomeErrorsNamingPluginAndFile) {
  Registry r;
  r.add_entry(local_entry(), "test");
  InputSource src = InputSource::from_memory("x", "walk.thr");
  CollectedDiagnostics d;
  Error e = test::error_of([&] { r.read(r.importer_for(src), src, {}, d); });
  EXPECT_EQ(e.code(), ErrorCode::plugin);
  EXPECT_EQ(std::string(e.what()), "walk.thr: plugin failed: boom [thrower]");
}

TEST(Registry, LookupByNameThenExtensionThenContent) {
  Registry r;
  r.add_entry(local_entry(), "test");
  EXPECT_EQ(r.importer_for(InputSource::from_memory("", "a.THR")).info().name, "thrower");
  EXPECT_EQ(r.importer_for(InputSource::from_memory("MAGIC...", "a.dat")).info().name, "sniffer");
  EXPECT_EQ(r.importer_for(InputSource::from_memory("", "a.thr"), "sniffer").info().name, "sniffer");
  Error e = test::error_of([&] { r.importer_for(InputSource::from_memory("???", "a.dat")); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input) << "an unrecognised file is bad input (exit status 2)";
  EXPECT_NE(e.message().find("name it with --from"), std::string::npos);
  EXPECT_NE(e.message().find("thrower, sniffer"), std::string::npos);
  Error unknown = test::error_of([&] { r.importer_for(InputSource::from_memory("", "a.thr"), "fbx"); });
  EXPECT_EQ(unknown.message(), "no importer named 'fbx' (known: thrower, sniffer)");
}

TEST(Registry, WrongAbiVersionIsRefused) {
  Registry r;
  MtkPluginEntry entry = local_entry();
  entry.abi_version = 99;
  Error e = test::error_of([&] { r.add_entry(entry, "test"); });
  EXPECT_EQ(e.code(), ErrorCode::plugin);
  EXPECT_NE(e.message().find("ABI version 99"), std::string::npos);
  EXPECT_TRUE(r.plugins().empty());
}

TEST(Registry, NameClashRefusesTheWholeLibrary) {
  Registry r;
  r.add_entry(local_entry(), "first");
  EXPECT_THROW(r.add_entry(local_entry(), "second"), Error);
  EXPECT_EQ(r.plugins().size(), 2u);
  EXPECT_EQ(r.plugins()[0].origin, "first");
}

TEST(Registry, AddOutsideRegistrationIsAnInternalError) {
  Registry r;
  EXPECT_THROW(r.add(std::make_shared<Thrower>()), Error);
}

TEST(Registry, LoadsAGoodModuleAndRefusesBadOnesByName) {
  Registry r;
  auto failures = r.load(plugin_dir);
  ASSERT_NE(r.find(PluginKind::exporter, "joint-list"), nullptr);
  const PluginRecord* good = r.find(PluginKind::exporter, "joint-list");
  EXPECT_EQ(good->version, "2.3.4");
  EXPECT_NE(good->origin.find("good_plugin.so"), std::string::npos);
  auto reason_for = [&](const std::string& file) {
    for (const auto& f : failures)
      if (f.path.find(file) != std::string::npos) return f.reason;
    return std::string("(not refused)");
  };
  EXPECT_NE(reason_for("wrong_abi_plugin.so")
                .find("plugin ABI version " + std::to_string(MTK_PLUGIN_ABI_VERSION + 41) + ", this mtk needs " +
                      std::to_string(MTK_PLUGIN_ABI_VERSION)),
            std::string::npos);
  EXPECT_NE(reason_for("not_a_plugin.so").find("no mtk_plugin_entry() symbol"), std::string::npos);
  EXPECT_NE(reason_for("garbage.so").find("cannot load"), std::string::npos);
  EXPECT_NE(reason_for("throwing_plugin.so").find("cannot find my licence file"), std::string::npos);
  EXPECT_EQ(r.find(PluginKind::exporter, "half-registered"), nullptr) << "a failed library must leave nothing behind";
  // The clashing plugin is accepted here (no built-in bvh in this registry) ...
  EXPECT_NE(r.find(PluginKind::importer, "bvh"), nullptr);
  // ... and refused where the built-in exists.
  Registry with_builtins;
  register_builtin_plugins(with_builtins);
  auto clash = with_builtins.load(plugin_dir / "clashing_plugin.so");
  ASSERT_EQ(clash.size(), 1u);
  EXPECT_EQ(clash[0].reason, "an importer named 'bvh' is already registered (from built-in)");
  EXPECT_EQ(with_builtins.find(PluginKind::importer, "bvh")->origin, "built-in");
  EXPECT_EQ(with_builtins.load(plugin_dir / "missing.so").at(0).reason, "no such file or directory");
}

TEST(Registry, AnEntryThatThrowsIsRefusedNotFatal) {
  // It threw out of the loader: std::terminate, exit 134.
  Registry r;
  auto failures = r.load(plugin_dir / "entry");
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures[0].reason, "mtk_plugin_entry() threw: the entry point itself failed");
}

TEST(Registry, PluginsSomeoneElseCouldHavePlacedAreNotLoaded) {
  // A library's constructors run when it loads, before any check: a folder every user can
  // write to, or a file of another user, is refused before dlopen.
  const fs::path dir = test::temp_dir() / "plugins";
  fs::create_directory(dir);
  fs::copy_file(plugin_dir / "good_plugin.so", dir / "good_plugin.so");
  fs::permissions(dir, fs::perms::all);  // 0777
  Registry open_folder;
  auto failures = open_folder.load(dir);
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_NE(failures[0].reason.find("its folder is writable by every user"), std::string::npos) << failures[0].reason;
  EXPECT_EQ(open_folder.find(PluginKind::exporter, "joint-list"), nullptr);
  fs::permissions(dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec);
  Registry closed_folder;
  EXPECT_TRUE(closed_folder.load(dir).empty());
  EXPECT_NE(closed_folder.find(PluginKind::exporter, "joint-list"), nullptr);
  if (::geteuid() == 0) {
    ASSERT_EQ(::chown((dir / "good_plugin.so").c_str(), 65534, 65534), 0);  // nobody
    Registry foreign;
    failures = foreign.load(dir);
    ASSERT_EQ(failures.size(), 1u);
    EXPECT_NE(failures[0].reason.find("the file belongs to another user (uid 65534"), std::string::npos) << failures[0].reason;
  }
}

}  // namespace
}  // namespace mtk
