// SPDX-License-Identifier: Apache-2.0
// read_frames on videos and image folders the test writes itself, and Reference::from_file.
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "rarm/error.h"
#include "rarm/opencv.h"
#include "rarm/reference.h"
#include "rarm/video.h"

namespace rarm {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(RARM_TEST_TMP_DIR) / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

cv::Mat bgr_frame(int t) {
  cv::Mat m(40, 48, CV_8UC3, cv::Scalar(20, 60, 120));
  cv::rectangle(m, cv::Rect(2 * t, 12, 10, 10), cv::Scalar(30, 200, 230), cv::FILLED);
  return m;
}

void expect_io_error(const std::string& path, const std::string& phrase) {
  try {
    read_frames(path);
    ADD_FAILURE() << "read " << path;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kIo);
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
  }
}

TEST(ReadFrames, ImageFolderInNameOrderAsRgb) {
  const fs::path dir = fresh_dir("folder");
  for (int t = 11; t >= 0; --t) {  // written out of order; names sort numerically thanks to padding
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", t);
    cv::imwrite((dir / name).string(), bgr_frame(t));
  }
  std::ofstream(dir / "notes.txt") << "not an image";
  const std::vector<Image> frames = read_frames(dir.string());
  ASSERT_EQ(frames.size(), 12u);
  EXPECT_EQ(frames[0].width, 48);
  EXPECT_EQ(frames[0].height, 40);
  const cv::Mat expected = bgr_frame(5);
  const uint8_t* px = &frames[5].rgb[(15 * 48 + 12) * 3];  // inside the square of frame 5
  const cv::Vec3b bgr = expected.at<cv::Vec3b>(15, 12);
  EXPECT_EQ(px[0], bgr[2]);
  EXPECT_EQ(px[2], bgr[0]);
}

TEST(ReadFrames, VideoFile) {
  const fs::path path = fresh_dir("video") / "clip.mp4";
  cv::VideoWriter writer(path.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 10, cv::Size(48, 40));
  ASSERT_TRUE(writer.isOpened()) << "OpenCV cannot write mp4v here";
  for (int t = 0; t < 10; ++t) writer.write(bgr_frame(t));
  writer.release();
  const std::vector<Image> frames = read_frames(path.string());
  EXPECT_EQ(frames.size(), 10u);
  EXPECT_EQ(frames[3].width, 48);
}

TEST(ReadFrames, ErrorsNameThePath) {
  expect_io_error("/nonexistent/clip.mp4", "/nonexistent/clip.mp4: no such file or folder");
  expect_io_error(fresh_dir("empty").string(), "folder holds no images");
  const fs::path garbage = fresh_dir("garbage") / "not_a_video.mp4";
  std::ofstream(garbage) << "definitely not a video";
  expect_io_error(garbage.string(), "not_a_video.mp4");
  const fs::path mixed = fresh_dir("mixed");
  cv::imwrite((mixed / "a.png").string(), bgr_frame(0));
  cv::imwrite((mixed / "b.png").string(), cv::Mat(20, 20, CV_8UC3, cv::Scalar(0)));
  expect_io_error(mixed.string(), "frame 1 is 20×20 but frame 0 is 48×40");
}

TEST(ReadFrames, ReferenceFromFolderEqualsFromFrames) {
  const fs::path dir = fresh_dir("reference");
  std::vector<cv::Mat> mats;
  for (int t = 0; t < 8; ++t) {
    mats.push_back(bgr_frame(t));
    cv::imwrite((dir / ("f" + std::to_string(t) + ".png")).string(), mats.back());
  }
  const auto model = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
  std::vector<FrameView> views;
  for (const cv::Mat& m : mats) views.push_back(frame_view(m));  // BGR views of the same pixels
  const auto a = Reference::from_file(model, dir.string());
  const auto b = Reference::from_frames(model, views);
  EXPECT_EQ(a->self_scores(), b->self_scores());
  try {
    Reference::from_file(model, (dir / "f0.png").string());  // one image is not a video
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f0.png"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rarm
