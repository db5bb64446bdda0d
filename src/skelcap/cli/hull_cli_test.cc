// `skelcap hull` end to end (issue 5): the skelcap binary (SKELCAP_CLI_BINARY)
// renders a small capture with `skelcap synth` (3 frames, masks only), then
// `skelcap hull` writes one PLY per frame of a range and one for --frame N;
// every file is read back and must be a closed 2-manifold hull of a body.
// Bad input: a range without a %d pattern, frames past the end, and a capture
// with one camera must fail with a message naming what is wrong.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "skelcap/hull/visual_hull.h"
#include "skelcap/viewer/viewer_data.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

const fs::path& TmpDir() {
  static const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / "hull_cli_test";
  return dir;
}

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

// Runs `skelcap <args>` with its output in a log file.
RunResult Skelcap(const std::string& args) {
  const fs::path log = TmpDir() / "last_command.log";
  const std::string cmd =
      std::string("'") + SKELCAP_CLI_BINARY + "' " + args + " > '" + log.string() + "' 2>&1";
  RunResult r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  return r;
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A closed 2-manifold body-sized hull: the MakeHuman body is ~0.07 m^3.
void ExpectBodyHull(const fs::path& ply) {
  ASSERT_TRUE(fs::exists(ply)) << ply;
  const HullMesh mesh = ReadHullPly(ply);
  EXPECT_GT(mesh.faces.size(), 200u) << ply;
  EXPECT_EQ(CheckClosedManifold(mesh), "") << ply;
  EXPECT_GT(mesh.Volume(), 0.03) << ply;
  EXPECT_LT(mesh.Volume(), 0.2) << ply;
}

class HullCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(TmpDir());
    fs::create_directories(TmpDir());
    const RunResult six = Skelcap("synth --out '" + (TmpDir() / "cap6").string() +
                                  "' --frames 3 --no-images --no-background");
    ASSERT_EQ(six.status, 0) << six.output;
    const RunResult one = Skelcap("synth --out '" + (TmpDir() / "cap1").string() +
                                  "' --frames 1 --cameras 1 --no-images --no-background");
    ASSERT_EQ(one.status, 0) << one.output;
  }
  static fs::path Cap6() { return TmpDir() / "cap6"; }
};

TEST_F(HullCli, RangeAndSingleFrameWriteClosedMeshes) {
  const fs::path out = TmpDir() / "range";
  fs::create_directories(out);
  const RunResult r = Skelcap("hull '" + Cap6().string() + "' --frames 0:3 --out '" +
                              (out / "hull_%06d.ply").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  int reported = 0;
  for (size_t at = r.output.find("hull: "); at != std::string::npos;
       at = r.output.find("hull: ", at + 1))
    ++reported;
  EXPECT_EQ(reported, 3) << r.output;
  int files = 0;
  for (const auto& e : fs::directory_iterator(out)) files += e.path().extension() == ".ply";
  EXPECT_EQ(files, 3);
  for (const char* name : {"hull_000000.ply", "hull_000001.ply", "hull_000002.ply"})
    ExpectBodyHull(out / name);

  // --frame N writes the same mesh as the range did for that frame.
  const fs::path single = TmpDir() / "single.ply";
  const RunResult s =
      Skelcap("hull '" + Cap6().string() + "' --frame 1 --out '" + single.string() + "'");
  ASSERT_EQ(s.status, 0) << s.output;
  ExpectBodyHull(single);
  EXPECT_EQ(ReadBytes(single), ReadBytes(out / "hull_000001.ply"));

  // --method epvh: a closed mesh of the same volume (EPVH omits the hull's
  // parts without viewing edges, ~1e-9 m^3 each; hull/epvh.h).
  const fs::path epvh = TmpDir() / "epvh.ply";
  const RunResult ep = Skelcap("hull '" + Cap6().string() + "' --frame 1 --method epvh --out '" +
                               epvh.string() + "'");
  ASSERT_EQ(ep.status, 0) << ep.output;
  EXPECT_NE(ep.output.find("[epvh: "), std::string::npos) << ep.output;
  ExpectBodyHull(epvh);
  const double vf = ReadHullPly(single).Volume(), ve = ReadHullPly(epvh).Volume();
  EXPECT_NEAR(ve, vf, 1e-6 * vf);
  const RunResult bad = Skelcap("hull '" + Cap6().string() + "' --frame 1 --method voxels --out '" +
                                (TmpDir() / "bad.ply").string() + "'");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--method"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(TmpDir() / "bad.ply"));

  // OBJ by extension.
  const fs::path obj = TmpDir() / "single.obj";
  const RunResult o = Skelcap("hull '" + Cap6().string() + "' --frame 2 --out '" + obj.string() + "'");
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(ReadBytes(obj).find("\nf "), std::string::npos);
}

TEST_F(HullCli, BadInputFailsWithAClearMessage) {
  // A range needs a %d pattern.
  const RunResult nopat = Skelcap("hull '" + Cap6().string() + "' --frames 0:2 --out '" +
                                  (TmpDir() / "x.ply").string() + "'");
  EXPECT_NE(nopat.status, 0);
  EXPECT_NE(nopat.output.find("needs a pattern"), std::string::npos) << nopat.output;
  EXPECT_FALSE(fs::exists(TmpDir() / "x.ply"));
  // Frames past the end: the capture is named with its frame range.
  const RunResult past = Skelcap("hull '" + Cap6().string() + "' --frames 2:9 --out '" +
                                 (TmpDir() / "p_%06d.ply").string() + "'");
  EXPECT_NE(past.status, 0);
  EXPECT_NE(past.output.find(Cap6().string()), std::string::npos) << past.output;
  EXPECT_NE(past.output.find("0:3"), std::string::npos) << past.output;
  // One camera: the capture and its camera are named.
  const fs::path cap1 = TmpDir() / "cap1";
  const RunResult one =
      Skelcap("hull '" + cap1.string() + "' --frame 0 --out '" + (TmpDir() / "one.ply").string() + "'");
  EXPECT_NE(one.status, 0);
  EXPECT_NE(one.output.find(cap1.string()), std::string::npos) << one.output;
  EXPECT_NE(one.output.find("at least two cameras"), std::string::npos) << one.output;
  EXPECT_NE(one.output.find("camera '"), std::string::npos) << one.output;
  EXPECT_FALSE(fs::exists(TmpDir() / "one.ply"));
}

}  // namespace
}  // namespace skelcap
