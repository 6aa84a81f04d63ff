#include "common/status_file.h"

#include <unistd.h>

#include <sstream>

#include "common/atomic_file.h"
#include "common/file_read.h"

namespace xgdrl {
namespace {

constexpr size_t kMaxStatusBytes = 64 << 10;

bool ValidKey(const std::string& key) {
  if (key.empty()) return false;
  for (char c : key) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') return false;
  }
  return true;
}

}  // namespace

Status WriteStatusFile(const std::string& path, const StatusFields& fields) {
  std::string text;
  for (const auto& [key, value] : fields) {
    if (!ValidKey(key) || value.find_first_of("\r\n") != std::string::npos) {
      return InvalidArgumentError("status field '" + key +
                                  "': keys have no whitespace and values no "
                                  "line breaks");
    }
    text += key + " " + value + "\n";
  }
  return WriteFileAtomically(path, text);
}

Status WriteServerStatus(const std::string& path, const std::string& state,
                         const std::string& endpoint,
                         const StatusFields& extra) {
  if (path.empty()) return Status::Ok();
  StatusFields fields = {{"state", state},
                         {"pid", std::to_string(::getpid())},
                         {"endpoint", endpoint}};
  fields.insert(fields.end(), extra.begin(), extra.end());
  return WriteStatusFile(path, fields);
}

StatusOr<StatusFields> ReadStatusFile(const std::string& path) {
  StatusOr<std::string> text = ReadSmallRegularFile(path, kMaxStatusBytes);
  if (text.status().code() == StatusCode::kOutOfRange) {
    return DataLossError(path + " is too large for a status file");
  }
  XG_RETURN_IF_ERROR(text.status());
  StatusFields fields;
  std::istringstream lines(*text);
  for (std::string line; std::getline(lines, line);) {
    const size_t space = line.find(' ');
    if (space == std::string::npos || space == 0) {
      return DataLossError(path + ": not a \"key value\" line: " + line);
    }
    fields.emplace_back(line.substr(0, space), line.substr(space + 1));
  }
  return fields;
}

}  // namespace xgdrl
