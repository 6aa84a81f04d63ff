#include "env/track_io.h"

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <opencv2/core.hpp>
#include <vector>

#include "common/file_read.h"

namespace xgdrl::env {
namespace {

constexpr char kFormat[] = "xgdrl-carracing-track";

Status FileError(StatusCode code, const std::string& path,
                 const std::string& what) {
  return Status(code, "track file " + path + ": " + what);
}

StatusOr<Track> ParseTrack(const cv::FileStorage& fs, const std::string& path) {
  const cv::FileNode root = fs.root();
  if (!root.isMap()) {
    return FileError(StatusCode::kDataLoss, path, "top level is not an object");
  }
  const cv::FileNode format = root["format"];
  if (!format.empty() && (!format.isString() || format.string() != kFormat)) {
    return FileError(StatusCode::kInvalidArgument, path,
                     std::string("\"format\" is not \"") + kFormat + "\"");
  }
  std::optional<uint64_t> seed;
  const cv::FileNode seed_node = root["seed"];
  if (!seed_node.empty() && !seed_node.isNone()) {
    if (seed_node.isString()) {
      const std::string text = seed_node.string();
      char* end = nullptr;
      errno = 0;
      const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno != 0 || text[0] == '-') {
        return FileError(StatusCode::kInvalidArgument, path,
                         "\"seed\" is not a 64-bit unsigned integer: " + text);
      }
      seed = v;
    } else if (seed_node.isInt() && static_cast<int>(seed_node) >= 0) {
      seed = static_cast<uint64_t>(static_cast<int>(seed_node));
    } else {
      return FileError(StatusCode::kInvalidArgument, path,
                       "\"seed\" must be a decimal string or a non-negative "
                       "integer");
    }
  }
  const cv::FileNode tiles = root["tiles"];
  if (tiles.empty() || !tiles.isInt()) {
    return FileError(StatusCode::kDataLoss, path,
                     "missing or non-integer \"tiles\"");
  }
  const cv::FileNode track = root["track"];
  if (track.empty() || !track.isSeq()) {
    return FileError(StatusCode::kDataLoss, path, "missing \"track\" array");
  }
  const int n = static_cast<int>(tiles);
  if (static_cast<int>(track.size()) != n) {
    return FileError(StatusCode::kDataLoss, path,
                     "\"tiles\" is " + std::to_string(n) +
                         " but \"track\" has " + std::to_string(track.size()) +
                         " points");
  }
  std::vector<TrackPoint> points;
  points.reserve(n);
  for (int i = 0; i < n; ++i) {
    const cv::FileNode row = track[i];
    if (!row.isSeq() || row.size() != 4) {
      return FileError(
          StatusCode::kDataLoss, path,
          "track point " + std::to_string(i) + " is not [alpha, beta, x, y]");
    }
    double v[4];
    for (int k = 0; k < 4; ++k) {
      const cv::FileNode e = row[k];
      if (!e.isReal() && !e.isInt()) {
        return FileError(
            StatusCode::kDataLoss, path,
            "track point " + std::to_string(i) + " has a non-numeric value");
      }
      v[k] = e.isInt() ? static_cast<double>(static_cast<int>(e))
                       : static_cast<double>(e);
    }
    points.push_back({v[0], v[1], v[2], v[3]});
  }
  StatusOr<Track> t = TrackFromPoints(std::move(points), seed);
  if (!t.ok()) {
    return FileError(t.status().code(), path, t.status().message());
  }
  return t;
}

}  // namespace

Status WriteTrackJson(const Track& track, const std::string& path) {
  try {
    cv::FileStorage fs(path,
                       cv::FileStorage::WRITE | cv::FileStorage::FORMAT_JSON);
    if (!fs.isOpened()) {
      return FileError(StatusCode::kNotFound, path, "cannot open for writing");
    }
    fs << "format" << kFormat;
    if (track.seed.has_value()) fs << "seed" << std::to_string(*track.seed);
    fs << "tiles" << track.num_tiles();
    fs << "track"
       << "[";
    for (const TrackPoint& p : track.points) {
      fs << "[:" << p.alpha << p.beta << p.x << p.y << "]";
    }
    fs << "]";
    fs.release();
  } catch (const cv::Exception& e) {
    return FileError(StatusCode::kInternal, path,
                     std::string("write failed: ") + e.what());
  }
  return Status::Ok();
}

StatusOr<Track> ReadTrackJson(const std::string& path) {
  StatusOr<std::string> json = ReadSmallRegularFile(path, kMaxTrackJsonBytes);
  if (!json.ok()) {
    // The message already names the path.
    return Status(json.status().code(),
                  "track file " + json.status().message());
  }
  return ParseTrackJson(*json, path);
}

StatusOr<Track> ParseTrackJson(const std::string& json,
                               const std::string& name) {
  if (json.size() > kMaxTrackJsonBytes) {
    return FileError(StatusCode::kOutOfRange, name,
                     std::to_string(json.size()) + " bytes, more than " +
                         std::to_string(kMaxTrackJsonBytes));
  }
  // FileStorage reads an empty buffer as an empty document; say so.
  if (json.find_first_not_of(" \t\r\n") == std::string::npos) {
    return FileError(StatusCode::kDataLoss, name, "empty, not a JSON document");
  }
  try {
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::MEMORY |
                                 cv::FileStorage::FORMAT_JSON);
    if (!fs.isOpened()) {
      return FileError(StatusCode::kDataLoss, name, "not a JSON document");
    }
    return ParseTrack(fs, name);
  } catch (const cv::Exception& e) {
    return FileError(StatusCode::kDataLoss, name,
                     std::string("malformed JSON: ") + e.err);
  }
}

}  // namespace xgdrl::env
