// CLI tests of malformed inputs (every mesh file under tests/data/bad/, found
// when the test binary starts) and of usage errors: exit statuses 2 and 1 of
// SPEC.md, one "error: " line naming the file, and no output left behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "run_command.h"
#include "test_files.h"
#include "test_names.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using testing_cmd::CommandResult;
using testing_cmd::run_command;

// Extensions viscell reads; other files in bad/ (README.md, .mtl or .bin
// sidecars) are not inputs themselves.
const std::vector<std::string> kMeshExtensions = {".obj", ".ply", ".off", ".stl", ".gltf", ".glb", ".drc"};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> bad_files() {
  std::vector<std::string> out;
  std::error_code ec;
  const fs::path dir = testing_paths::data("bad");
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::string ext = lower(it->path().extension().string());
    if (std::find(kMeshExtensions.begin(), kMeshExtensions.end(), ext) == kMeshExtensions.end()) continue;
    out.push_back(fs::relative(it->path(), dir).string());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) out.push_back("no_bad_files_found");
  return out;
}

CommandResult viscell(const std::vector<std::string>& args) {
  std::vector<std::string> argv{testing_paths::viscell()};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_command(argv, testing_cmd::with_timeout(60));
}

/// stderr is exactly one line, "error: ...", that contains `name`.
void expect_one_error_line(const CommandResult& r, const std::string& name) {
  ASSERT_FALSE(r.err.empty()) << "no message on stderr";
  const size_t nl = r.err.find('\n');
  EXPECT_TRUE(nl == std::string::npos || nl == r.err.size() - 1) << "stderr has more than one line:\n" << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << "stderr does not start with 'error: ': " << r.err;
  EXPECT_NE(r.err.find(name), std::string::npos) << "the message does not name '" << name << "': " << r.err;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

class BadInput : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "no_bad_files_found") GTEST_FAIL() << "no mesh file under " << testing_paths::data("bad");
  }
  std::string path() const { return testing_paths::data("bad/" + GetParam()); }
  std::string file_name() const { return fs::path(GetParam()).filename().string(); }
};

TEST_P(BadInput, InfoExitsTwoWithOneErrorLine) {
  CommandResult r = viscell({"info", path(), "--json"});
  EXPECT_EQ(r.exit_code, 2) << r.describe();
  EXPECT_FALSE(r.timed_out);
  EXPECT_TRUE(r.out.empty()) << "stdout should be empty on error, got: " << r.out.substr(0, 500);
  expect_one_error_line(r, file_name());
}

TEST_P(BadInput, ConvertExitsTwoAndLeavesNoFile) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  const std::string out = tmp.file("x.ply");
  CommandResult r = viscell({"convert", path(), out});
  EXPECT_EQ(r.exit_code, 2) << r.describe();
  EXPECT_TRUE(r.out.empty()) << r.out.substr(0, 500);
  expect_one_error_line(r, file_name());
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(tmp.entries().empty()) << "left behind: " << join(tmp.entries());
}

INSTANTIATE_TEST_SUITE_P(Files, BadInput, ::testing::ValuesIn(bad_files()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           return testing_names::identifier(i.param);
                         });

TEST(BadInputCli, NonexistentInputIsBadInput) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  const std::string missing = tmp.file("no_such_mesh.obj");
  CommandResult r = viscell({"info", missing, "--json"});
  EXPECT_EQ(r.exit_code, 2) << r.describe();
  EXPECT_TRUE(r.out.empty()) << r.out;
  expect_one_error_line(r, "no_such_mesh.obj");

  r = viscell({"convert", missing, tmp.file("y.ply")});
  EXPECT_EQ(r.exit_code, 2) << r.describe();
  expect_one_error_line(r, "no_such_mesh.obj");
  EXPECT_TRUE(tmp.entries().empty()) << "left behind: " << join(tmp.entries());
}

TEST(BadInputCli, DirectoryAsInputIsBadInput) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  const std::string dir = tmp.file("folder.obj");
  fs::create_directory(dir);
  CommandResult r = viscell({"info", dir, "--json"});
  EXPECT_EQ(r.exit_code, 2) << r.describe();
  EXPECT_TRUE(r.out.empty()) << r.out;
  expect_one_error_line(r, "folder.obj");
}

// Usage errors: exit 1, a message on stderr, nothing on stdout.
TEST(BadInputCli, UsageErrorsExitOne) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  const std::string spot = testing_paths::shared("cad/spot.obj");
  const std::string out = tmp.file("out.ply");
  const std::vector<std::vector<std::string>> cases = {
      {"no-such-command"},
      {"info", spot, "--no-such-option"},
      {"info", spot, "--json", "--threads"},  // option without its value
      {"info"},                               // missing MESH
      {"convert", spot},                      // missing OUT
      {"convert"},
      {"convert", spot, out, "--draco-level", "11"},  // out of range 0..10
      {"convert", spot, out, "--draco-level", "high"},
      {"convert", spot, out, "--quantize-position-bits", "-3"},
      {"help", "no-such-command"},
  };
  for (const auto& args : cases) {
    SCOPED_TRACE("viscell " + join(args));
    CommandResult r = viscell(args);
    EXPECT_EQ(r.exit_code, 1) << r.describe();
    EXPECT_FALSE(r.err.empty()) << "a usage error should say what is wrong on stderr";
    EXPECT_TRUE(r.out.empty()) << "stdout: " << r.out.substr(0, 300);
    EXPECT_FALSE(fs::exists(out));
  }
}

// An output whose format cannot be told from its name: refused, nothing written.
TEST(BadInputCli, UnknownOutputFormatWritesNothing) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  CommandResult r = viscell({"convert", testing_paths::shared("cad/spot.obj"), tmp.file("out.xyz")});
  EXPECT_TRUE(r.exit_code == 1 || r.exit_code == 2) << r.describe();
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_TRUE(tmp.entries().empty()) << "left behind: " << join(tmp.entries());
}

// An output folder that does not exist: the write fails, nothing is created.
TEST(BadInputCli, MissingOutputFolderFailsCleanly) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  CommandResult r = viscell({"convert", testing_paths::shared("cad/spot.obj"), tmp.file("missing/out.ply")});
  EXPECT_NE(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("out.ply"), std::string::npos) << r.err;
  EXPECT_TRUE(tmp.entries().empty()) << "left behind: " << join(tmp.entries());
}

}  // namespace

namespace {

// The helper itself: both pipes drained concurrently, stdin fed, timeouts kill.
TEST(RunCommandHelper, CapturesLargeOutputOnBothPipesAndStdin) {
  testing_cmd::CommandOptions opt;
  opt.stdin_data = std::string(3 << 20, 'x');  // larger than a pipe buffer
  // Copies stdin to stdout and 1 MiB of zeros to stderr.
  CommandResult r = run_command({"sh", "-c", "cat; head -c 1048576 /dev/zero >&2; exit 7"}, opt);
  EXPECT_EQ(r.exit_code, 7) << r.spawn_error;
  EXPECT_EQ(r.out, opt.stdin_data);
  EXPECT_EQ(r.err.size(), 1048576u);
  EXPECT_FALSE(r.timed_out);
}

TEST(RunCommandHelper, TimeoutKillsTheChild) {
  CommandResult r = run_command({"sleep", "30"}, testing_cmd::with_timeout(0.3));
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.term_signal, SIGKILL);
  CommandResult missing = run_command({"/nonexistent/program"});
  // glibc reports the failed exec from posix_spawn itself; others exit 127.
  EXPECT_TRUE(!missing.spawn_error.empty() || missing.exit_code == 127) << missing.describe();
}

}  // namespace
