// A process's machine-readable status for its supervisor: one "key value"
// line per field, replaced whole on every write (common/atomic_file.h), so a
// reader sees the previous status or the new one, never a torn file. The
// cluster script reads the bound endpoints and the learner's progress from
// these files instead of parsing log text.
//
//   XG_RETURN_IF_ERROR(WriteStatusFile(path, {{"state", "running"},
//                                             {"endpoint", endpoint}}));
#ifndef XGDRL_COMMON_STATUS_FILE_H_
#define XGDRL_COMMON_STATUS_FILE_H_

#include <string>
#include <utility>
#include <vector>

#include "common/status.h"

namespace xgdrl {

using StatusFields = std::vector<std::pair<std::string, std::string>>;

// Writes the fields in order. InvalidArgument for an empty key, a key with
// whitespace or a value with a line break; Unavailable on an I/O error.
Status WriteStatusFile(const std::string& path, const StatusFields& fields);

// A server's status: its state ("running", "stopped"), pid and bound
// endpoint, then `extra`. Nothing is written when `path` is empty.
Status WriteServerStatus(const std::string& path, const std::string& state,
                         const std::string& endpoint,
                         const StatusFields& extra = {});

// The fields of a status file, in order. NotFound if it does not exist;
// DataLoss for a line that is not "key value".
StatusOr<StatusFields> ReadStatusFile(const std::string& path);

}  // namespace xgdrl

#endif  // XGDRL_COMMON_STATUS_FILE_H_
