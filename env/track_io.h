// Track files: JSON that replays a track here or in Gymnasium.
//
// Format (UTF-8 JSON object):
//   {
//     "format": "xgdrl-carracing-track",   // optional on read
//     "seed": "0",                          // optional; decimal string
//     (64-bit) "tiles": 319,                         // must equal len(track)
//     "track": [[alpha, beta, x, y], ...]   // Gymnasium's env.unwrapped.track
//   }
// Doubles are written with 17 significant digits, so a round trip is exact.
// From Python: json.dump({"tiles": len(t), "track": [list(p) for p in t]},
// f) with t = env.unwrapped.track writes a file this reads.
//
// Parsing uses OpenCV's cv::FileStorage (JSON mode); errors (missing file,
// bad JSON, missing or mistyped keys, inconsistent counts, invalid tracks)
// come back as a Status naming the file and the problem.
#ifndef XGDRL_ENV_TRACK_IO_H_
#define XGDRL_ENV_TRACK_IO_H_

#include <cstddef>
#include <string>

#include "common/status.h"
#include "env/track.h"

namespace xgdrl::env {

// Track files are small (a few tens of KiB); larger input is refused.
inline constexpr size_t kMaxTrackJsonBytes = size_t{1} << 20;

Status WriteTrackJson(const Track& track, const std::string& path);
// Reads a regular file of at most kMaxTrackJsonBytes (a FIFO or device is
// refused without blocking: common/file_read.h).
StatusOr<Track> ReadTrackJson(const std::string& path);
// The same from the file's contents; `name` labels errors.
StatusOr<Track> ParseTrackJson(const std::string& json,
                               const std::string& name);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_TRACK_IO_H_
