// Organized PCD reading (stages/io/pcd_reader) on the real pcl_table_scene_mug cloud, and a non-organized
// one.
#include <gtest/gtest.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include "graspflow/stages/io/pcd_reader.hpp"
#include "io_test_util.hpp"

using namespace gf::io;

static const std::string kMug = GF_TEST_DATA "/pcl_table_scene_mug/table_scene_mug_stereo_textured.pcd";

TEST(PcdReader, RealTableSceneMug) {
  PcdFrame f = read_pcd(kMug);
  EXPECT_EQ(f.camera.width, 640);
  EXPECT_EQ(f.camera.height, 480);
  EXPECT_EQ(f.nan_points, 97920);
  EXPECT_EQ(f.xyz.size(), 307200u - 97920u);
  double zmin = 1e9, zmax = 0;
  for (const auto& p : f.xyz) zmin = std::min(zmin, p.z()), zmax = std::max(zmax, p.z());
  EXPECT_NEAR(zmin, 0.69, 0.005);
  EXPECT_NEAR(zmax, 2.59, 0.005);
  // Depth image: z on the grid, NaN elsewhere.
  int finite = 0;
  for (int r = 0; r < 480; ++r)
    for (int c = 0; c < 640; ++c) finite += std::isfinite(f.depth.at<float>(r, c));
  EXPECT_EQ(finite, 307200 - 97920);
  // Fitted intrinsics. The cloud is an exact pinhole projection (the fit's residual is ~0.003 px), so the
  // only slack needed is the README's own rounding: fx to 0.01 px (+-0.005), cx and cy to 0.1 px (+-0.05).
  EXPECT_NEAR(f.camera.fx, 964.36, 0.006);
  EXPECT_NEAR(f.camera.fy, 964.36, 0.006);
  EXPECT_NEAR(f.camera.cx, 319.8, 0.05);
  EXPECT_NEAR(f.camera.cy, 223.4, 0.05);
  EXPECT_LT(f.fit.rms_u_px, 0.05);
  EXPECT_LT(f.fit.rms_v_px, 0.05);
  EXPECT_EQ(f.fit.points, 307200 - 97920);
  // The file's header says VIEWPOINT 0 0 0 0 1 0 0 (qw qx qy qz = 0 1 0 0): a half turn about x.
  EXPECT_TRUE(f.has_viewpoint);
  EXPECT_TRUE(
      f.viewpoint.rotation().isApprox(Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal()), 1e-6));
  std::printf("fit: fx %.3f fy %.3f cx %.3f cy %.3f rms %.3f/%.3f px\n", f.camera.fx, f.camera.fy,
              f.camera.cx, f.camera.cy, f.fit.rms_u_px, f.fit.rms_v_px);
  EXPECT_FALSE(f.rgb.empty());  // rgba varies (a projected texture, but colour as the cloud stores it)
}

TEST(PcdReader, NotOrganizedIsAClearError) {
  gf::io::test::TempDir d("pcd");
  pcl::PointCloud<pcl::PointXYZ> c;
  for (int i = 0; i < 100; ++i) c.push_back(pcl::PointXYZ(float(i) * 0.01f, 0, 1));
  pcl::io::savePCDFileASCII(d / "flat.pcd", c);
  try {
    read_pcd(d / "flat.pcd");
    FAIL() << "non-organized cloud accepted";
  } catch (const PcdError& e) {
    EXPECT_EQ(e.reason, "not organized");
    EXPECT_NE(std::string(e.what()).find("flat.pcd"), std::string::npos);
  }
  gf::io::test::write_text(d / "junk.pcd", "not a pcd at all\n");
  try {
    read_pcd(d / "junk.pcd");
    FAIL() << "junk accepted";
  } catch (const PcdError& e) {
    EXPECT_EQ(e.reason, "unreadable pcd");
  }
  // Files PCL's own reader would crash on: checked before PCL sees them.
  const char* junk[] = {
      "", "VERSION 0.7\n",
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nHEIGHT 0\nPOINTS 0\nDATA ascii\n",
      "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA binary\n",
      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 5\nDATA binary\n"};
  for (const char* j : junk) {
    gf::io::test::write_text(d / "j.pcd", j);
    try {
      read_pcd(d / "j.pcd");
      ADD_FAILURE() << "accepted: " << j;
    } catch (const PcdError& e) {
      EXPECT_EQ(e.reason, "unreadable pcd") << e.what();
    }
  }
  std::filesystem::remove(d / "j.pcd");
  EXPECT_THROW(read_pcd(d / "none.pcd"), PcdError);
  auto files = list_pcd(d.str());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_LT(files[0], files[1]);  // name order
}

// The header's sizes are checked against the file before anything is allocated from them.
TEST(PcdReader, HeaderSizesAreCheckedAgainstTheFileSize) {
  const std::string corpus = GF_SOURCE_DIR "/tests/fuzz/corpus/pcd/";
  // 1 KB that claims 20000x20000 points: PCL would ask for 6.4 GB.
  try {
    read_pcd(corpus + "huge_claim.pcd");
    FAIL() << "huge claim accepted";
  } catch (const PcdError& e) {
    EXPECT_EQ(e.reason, "unreadable pcd");
    const std::string m = e.what();
    EXPECT_NE(m.find("huge_claim.pcd"), std::string::npos) << m;
    EXPECT_NE(m.find("claims 400000000 points (20000x20000)"), std::string::npos) << m;
  }
  // The seeds read; every truncation of them is refused by the check (a clear error, never bad_alloc).
  gf::io::test::TempDir d("pcd_sizes");
  for (const char* name : {"small_binary.pcd", "small_ascii.pcd"}) {
    SCOPED_TRACE(name);
    const PcdFrame f = read_pcd(corpus + name);
    EXPECT_EQ(f.depth.cols, 5);
    EXPECT_EQ(f.depth.rows, 5);
    std::ifstream in(corpus + name, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t header = bytes.find("DATA");
    const std::size_t body = bytes.find('\n', header) + 1;
    // binary: any byte short; ascii: short by more than the last point's line
    const std::size_t shortest_ok =
        std::string(name) == "small_binary.pcd" ? bytes.size() : body + 2 * 4 * 25 - 1;
    for (std::size_t n = body; n < shortest_ok; n += 7) {
      gf::io::test::write_text(d / "cut.pcd", bytes.substr(0, n));
      try {
        read_pcd(d / "cut.pcd");
        ADD_FAILURE() << "accepted " << n << " of " << bytes.size() << " bytes";
      } catch (const PcdError& e) {
        EXPECT_EQ(e.reason, "unreadable pcd") << e.what();
      }
    }
  }
  // binary_compressed: the block's sizes must fit the file and the point count.
  const std::string hdr =
      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2000\nHEIGHT 2000\nPOINTS 4000000\nDATA "
      "binary_compressed\n";
  auto compressed = [&](uint32_t csize, uint32_t usize) {
    std::string s = hdr;
    s.append(reinterpret_cast<const char*>(&csize), 4).append(reinterpret_cast<const char*>(&usize), 4);
    return s + std::string(100, 'x');
  };
  for (const auto& [c, u] : std::vector<std::pair<uint32_t, uint32_t>>{
           {100, 48'000'000}, {1'000'000, 48'000'000}, {100, 12}, {0, 48'000'000}}) {
    gf::io::test::write_text(d / "c.pcd", compressed(c, u));
    EXPECT_THROW(read_pcd(d / "c.pcd"), PcdError) << c << " " << u;
  }
  // Sizes and types PCL does not define.
  for (const char* j :
       {"FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n",
        "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n",
        "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n",
        "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA zip\n"}) {
    gf::io::test::write_text(d / "t.pcd", std::string(j) + std::string(200, '1'));
    EXPECT_THROW(read_pcd(d / "t.pcd"), PcdError) << j;
  }
}

// PCL's header parser matches keywords by prefix, in any order, reads header lines past DATA until a line
// that is not one, and ends the header at a blank line that is not empty. fuzz_pcd's SEGVs inside
// pcl::PCDReader::read: `COLUMNS179514` right after `DATA ascii` is a FIELDS line with no fields to PCL
// (corpus/pcd/columns_after_data.pcd); a first line of only `\r` ends PCL's header before any field
// (corpus/pcd/blank_line_ends_header.pcd). Such headers are refused before PCL sees them, naming the file,
// the line and the keyword.
TEST(PcdReader, HeaderLinesPclWouldReadDifferentlyAreRefused) {
  const std::string corpus = GF_SOURCE_DIR "/tests/fuzz/corpus/pcd/";
  try {
    read_pcd(corpus + "columns_after_data.pcd");
    FAIL() << "a header line after DATA accepted";
  } catch (const PcdError& e) {
    EXPECT_EQ(e.reason, "unreadable pcd");
    EXPECT_EQ(
        std::string(e.what()),
        corpus +
            "columns_after_data.pcd: not a readable PCD file: line 11 after DATA ('COLUMNS179514') is a "
            "COLUMNS (FIELDS) header line to PCL's reader (it matches keywords by prefix and reads "
            "header lines past DATA), which would redefine the cloud after this check");
  }
  try {
    read_pcd(corpus + "blank_line_ends_header.pcd");
    FAIL() << "a header after a blank line accepted";
  } catch (const PcdError& e) {
    EXPECT_EQ(e.reason, "unreadable pcd");
    EXPECT_EQ(std::string(e.what()),
              corpus +
                  "blank_line_ends_header.pcd: not a readable PCD file: line 1 is blank "
                  "but not empty (PCL's reader ends the header there, before DATA)");
  }
  // The same on a sound 5x5 cloud: each line PCL takes for header after DATA is refused; a comment or an
  // empty line after DATA is skipped by PCL too, and the points that follow read.
  const std::string head =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 5\nHEIGHT 5\nPOINTS 25\nDATA "
      "ascii\n";
  std::string points;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c)
      points += std::to_string(0.01 * (c - 2)) + " " + std::to_string(0.01 * (r - 2)) + " 1\n";
  gf::io::test::TempDir d("pcd_after_data");
  gf::io::test::write_text(d / "ok.pcd", head + "# a comment\n\n" + points);
  EXPECT_EQ(read_pcd(d / "ok.pcd").depth.rows, 5);
  for (const char* line : {"COLUMNS179514\n", "FIELDSx y\n", "SIZE 8 8 8\n", "# c\nCOUNT 2 2 2\n",
                           "POINTS 1\n", "DATA binary\n", "  WIDTH 1\n"}) {
    SCOPED_TRACE(line);
    gf::io::test::write_text(d / "after.pcd", head + line + points);
    try {
      read_pcd(d / "after.pcd");
      ADD_FAILURE() << "accepted";
    } catch (const PcdError& e) {
      EXPECT_EQ(e.reason, "unreadable pcd");
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(d / "after.pcd" + std::string(": "), 0), 0u) << m;
      EXPECT_NE(m.find("after DATA"), std::string::npos) << m;
    }
  }
  // Before DATA: each keyword once, in the PCD order (a SIZE after COUNT drops the counts from PCL's
  // offsets), no blank line that is not empty, 7 numbers in VIEWPOINT, printable ASCII only.
  const std::pair<const char*, const char*> bad[] = {
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 2 2 2\nSIZE 4 4 4\nWIDTH 5\nHEIGHT 5\nPOINTS 25\nDATA "
       "ascii\n",
       "header field SIZE (line 5) after COUNT"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\nWIDTH 5\nHEIGHT 5\nPOINTS 25\nDATA ascii\n",
       "header field WIDTH (line 5) given twice"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\nHEIGHT 5\nPOINTS 25\nCOUNT 1 1 1\nDATA ascii\n",
       "header field COUNT (line 7) after POINTS"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n \r\nWIDTH 5\nHEIGHT 5\nPOINTS 25\nDATA ascii\n",
       "line 4 is blank but not empty"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\nHEIGHT 5\nVIEWPOINT 0 0 0 1 0 0\nPOINTS 25\nDATA "
       "ascii\n",
       "bad VIEWPOINT line"},
      {"FIELDS x y\vz\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\nHEIGHT 5\nPOINTS 25\nDATA ascii\n",
       "header field FIELDS (line 1) holds byte 0x0b, not printable ASCII"}};
  for (const auto& [h, msg] : bad) {
    SCOPED_TRACE(h);
    gf::io::test::write_text(d / "order.pcd", h + points);
    try {
      read_pcd(d / "order.pcd");
      ADD_FAILURE() << "accepted";
    } catch (const PcdError& e) {
      EXPECT_EQ(e.reason, "unreadable pcd");
      EXPECT_NE(std::string(e.what()).find(msg), std::string::npos) << e.what();
    }
  }
}

TEST(PcdReader, StampFromFileName) {
  EXPECT_EQ(stamp_from_filename("/x/1305031102.175304.pcd"), 1305031102175304000LL);
  EXPECT_EQ(stamp_from_filename("frame_12.5.pcd"), 12'500'000'000LL);
  EXPECT_FALSE(stamp_from_filename("frame_0001.pcd"));
  EXPECT_FALSE(stamp_from_filename("mug.pcd"));
}
