// verify: ok only for a whole blob near the image centre; every refusal names its reason.
#include "graspflow/stages/vision/verify.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/vision/blob_detect.hpp"

using gf::vision::verify_blob;
using gf::vision::VerifyConfig;

namespace {

gf::Blobs blobs_of_rect(cv::Rect r) {
  cv::Mat m(480, 640, CV_8UC1, cv::Scalar(0));
  cv::rectangle(m, r, 255, cv::FILLED);
  return gf::vision::blob_detect(m);
}

}  // namespace

TEST(Verify, WholeCentredBlobIsOk) {
  const gf::Verdict v = verify_blob(blobs_of_rect({280, 200, 80, 80}));
  EXPECT_TRUE(v.ok) << v.reason;
  EXPECT_TRUE(v.reason.empty());
}

TEST(Verify, NoBlob) {
  const gf::Verdict v = verify_blob(gf::vision::blob_detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))));
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.reason, "no blob (empty mask)");
}

TEST(Verify, BorderWithinTheMargin) {
  // Box x 2..41: 2 px from the left border, within the default margin of 2.
  gf::Verdict v = verify_blob(blobs_of_rect({2, 200, 40, 40}));
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.reason, "blob touches the left border (margin 2 px)");
  // 3 px away is clear of the border (but far from the centre).
  v = verify_blob(blobs_of_rect({3, 200, 40, 40}), VerifyConfig{0, 2.0, 2});
  EXPECT_TRUE(v.ok) << v.reason;
  v = verify_blob(blobs_of_rect({600, 0, 40, 30}));
  EXPECT_EQ(v.reason, "blob touches the top and right borders (margin 2 px)");
  v = verify_blob(blobs_of_rect({300, 470, 40, 10}));
  EXPECT_EQ(v.reason, "blob touches the bottom border (margin 2 px)");
}

TEST(Verify, CentreRadius) {
  // Default limit: 0.5 x min(640, 480) / 2 = 120 px around (319.5, 239.5).
  gf::Verdict v = verify_blob(blobs_of_rect({510, 220, 40, 40}));  // centre (529.5, 239.5): 210 px off
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.reason, "centre 210 px from image centre, limit 120 px");
  v = verify_blob(blobs_of_rect({419, 220, 40, 40}));  // centre 119 px off
  EXPECT_TRUE(v.ok) << v.reason;
  v = verify_blob(blobs_of_rect({421, 220, 40, 40}));  // 121 px off
  EXPECT_FALSE(v.ok);
  // With a camera, the principal point is the centre.
  gf::Camera cam;
  cam.cx = 420;
  v = verify_blob(blobs_of_rect({510, 220, 40, 40}), VerifyConfig{}, &cam);
  EXPECT_TRUE(v.ok) << v.reason;
}

TEST(Verify, BlobIndexAndUnknownSize) {
  gf::Verdict v = verify_blob(blobs_of_rect({280, 200, 80, 80}), VerifyConfig{1, 0.5, 2});
  EXPECT_EQ(v.reason, "no blob at index 1 (1 blobs)");
  gf::Blobs no_size = blobs_of_rect({280, 200, 80, 80});
  no_size.image_size = {};
  EXPECT_THROW(verify_blob(no_size), std::invalid_argument);
  gf::Camera cam;
  EXPECT_TRUE(verify_blob(no_size, VerifyConfig{}, &cam).ok);
}
