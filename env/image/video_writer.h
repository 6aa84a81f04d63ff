// VideoWriter: RGB frames to an MP4 file (cv::VideoWriter, fourcc mp4v),
// e.g. for recording an evaluation episode in the human view.
//
//   XG_ASSIGN_OR_RETURN(auto video, VideoWriter::Open("ep.mp4", 600, 400, 50));
//   XG_RETURN_IF_ERROR(video->Write(rgb));   // 400 x 600 x 3 bytes
//   XG_RETURN_IF_ERROR(video->Close());      // also done by the destructor
//
// Not thread-safe; blocks on encoding and file I/O.
#ifndef XGDRL_ENV_IMAGE_VIDEO_WRITER_H_
#define XGDRL_ENV_IMAGE_VIDEO_WRITER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace cv {
class VideoWriter;
}

namespace xgdrl::env {

class VideoWriter {
 public:
  // InvalidArgument for a size < 1 or fps <= 0; Unavailable if OpenCV cannot
  // open the file for writing (bad directory, no mp4v encoder).
  static StatusOr<std::unique_ptr<VideoWriter>> Open(const std::string& path,
                                                     int width, int height,
                                                     double fps);
  ~VideoWriter();

  // Appends one RGB frame of the opened size. InvalidArgument on a size
  // mismatch; FailedPrecondition after Close.
  Status Write(const std::vector<uint8_t>& rgb);

  // Finishes the file. Idempotent.
  Status Close();

  int frames_written() const { return frames_; }

 private:
  VideoWriter(std::unique_ptr<cv::VideoWriter> writer, std::string path,
              int width, int height);

  std::unique_ptr<cv::VideoWriter> writer_;
  std::string path_;
  int width_;
  int height_;
  int frames_ = 0;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_IMAGE_VIDEO_WRITER_H_
