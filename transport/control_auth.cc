#include "transport/control_auth.h"

#include "common/file_read.h"

namespace xgdrl::transport {
namespace {

std::string Trim(const std::string& s) {
  const char* ws = " \t\r\n";
  const size_t begin = s.find_first_not_of(ws);
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(ws) - begin + 1);
}

// Constant time in the contents, so a peer cannot find the token byte by
// byte from reply timings.
bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
}

}  // namespace

StatusOr<std::string> LoadControlToken(const proto::Endpoints& endpoints) {
  const std::string& path = endpoints.control_token_file();
  if (path.empty()) return std::string();
  StatusOr<std::string> text =
      ReadSmallRegularFile(path, kMaxControlTokenBytes);
  if (!text.ok()) {
    return text.status().WithContext("endpoints.control_token_file");
  }
  std::string token = Trim(*text);
  if (token.empty()) {
    return InvalidArgumentError("endpoints.control_token_file " + path +
                                " is blank");
  }
  return token;
}

Status AuthorizeControl(const proto::Control& control,
                        const std::string& token) {
  if (control.command() == proto::Control::STATS) return Status::Ok();
  if (token.empty()) {
    return PermissionDeniedError(
        "control commands other than STATS are disabled: this server has no "
        "endpoints.control_token_file");
  }
  if (!SameToken(control.token(), token)) {
    return PermissionDeniedError("wrong control token");
  }
  return Status::Ok();
}

}  // namespace xgdrl::transport
