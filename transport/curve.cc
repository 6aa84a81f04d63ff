#include "transport/curve.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "common/file_read.h"

namespace xgdrl::transport {
namespace {

constexpr size_t kMaxKeyFileBytes = 4096;
constexpr size_t kMaxAuthorizedKeys = 4096;
constexpr size_t kZ85KeyChars = 40;

bool IsZ85Key(const std::string& key) {
  static const char* kAlphabet =
      "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
      ".-:+=^!/*?&<>()[]{}@%$#";
  return key.size() == kZ85KeyChars &&
         key.find_first_not_of(kAlphabet) == std::string::npos;
}

struct KeyFile {
  std::string public_key, secret_key;
};

// Lines `public-key = "..."` and `secret-key = "..."`, '#' comments, blank
// lines; nothing else.
StatusOr<KeyFile> ParseKeyFile(const std::string& path) {
  XG_ASSIGN_OR_RETURN(std::string text,
                      ReadSmallRegularFile(path, kMaxKeyFileBytes));
  KeyFile file;
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    const size_t begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos || line[begin] == '#') continue;
    line = line.substr(begin, line.find_last_not_of(" \t\r") - begin + 1);
    const size_t eq = line.find('=');
    std::string name = eq == std::string::npos ? line : line.substr(0, eq);
    name.erase(name.find_last_not_of(" \t") + 1);
    std::string value = eq == std::string::npos ? "" : line.substr(eq + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    const bool quoted =
        value.size() >= 2 && value.front() == '"' && value.back() == '"';
    if (quoted) value = value.substr(1, value.size() - 2);
    std::string* slot = name == "public-key"   ? &file.public_key
                        : name == "secret-key" ? &file.secret_key
                                               : nullptr;
    if (slot == nullptr || !quoted || !IsZ85Key(value) || !slot->empty()) {
      return InvalidArgumentError(
          path + ":" + std::to_string(number) +
          ": expected public-key = \"Z85\" or secret-key = \"Z85\" once each "
          "(a 40-character Z85 key; write key files with xgdrl-keygen)");
    }
    *slot = value;
  }
  if (file.public_key.empty()) {
    return InvalidArgumentError(path + ": no public-key line");
  }
  return file;
}

Status WriteNewFile(const std::string& path, const std::string& text,
                    mode_t mode) {
  const int fd =
      ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) {
    if (errno == EEXIST) {
      return FailedPreconditionError(path + " exists; not overwritten");
    }
    return InternalError("cannot create " + path + ": " + std::strerror(errno));
  }
  // O_CREAT honours the umask; the secret file must be 0600 whatever it is.
  bool ok = ::fchmod(fd, mode) == 0;
  size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<size_t>(n);
  }
  ok = ::fsync(fd) == 0 && ok;
  ok = ::close(fd) == 0 && ok;
  if (!ok) return InternalError("cannot write " + path);
  return Status::Ok();
}

}  // namespace

StatusOr<CurveKeyPair> GenerateCurveKeyPair() {
  char public_key[kZ85KeyChars + 1];
  char secret_key[kZ85KeyChars + 1];
  if (zmq_curve_keypair(public_key, secret_key) != 0) {
    return InternalError(std::string("zmq_curve_keypair: ") +
                         zmq_strerror(zmq_errno()) +
                         " (libzmq built without CURVE?)");
  }
  return CurveKeyPair{public_key, secret_key};
}

namespace {

Status CheckKeyName(const std::string& name) {
  if (name.empty() || name.find_first_not_of(
                          "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                          "0123456789_-") != std::string::npos) {
    return InvalidArgumentError("key name '" + name +
                                "': use letters, digits, '_' and '-'");
  }
  return Status::Ok();
}

std::string PublicLine(const std::string& key) {
  return "public-key = \"" + key + "\"\n";
}

}  // namespace

Status WriteCurveKeyFiles(const std::string& dir, const std::string& name,
                          const CurveKeyPair& pair) {
  XG_RETURN_IF_ERROR(CheckKeyName(name));
  if (!IsZ85Key(pair.public_key) || !IsZ85Key(pair.secret_key)) {
    return InvalidArgumentError("not a Z85 key pair");
  }
  XG_RETURN_IF_ERROR(WriteNewFile(
      dir + "/" + name + ".key_secret",
      "# xgdrl CURVE key pair '" + name + "': keep this file private\n" +
          PublicLine(pair.public_key) + "secret-key = \"" + pair.secret_key +
          "\"\n",
      0600));
  return WriteCurvePublicKeyFile(dir, name, pair.public_key);
}

Status WriteCurvePublicKeyFile(const std::string& dir, const std::string& name,
                               const std::string& public_key) {
  XG_RETURN_IF_ERROR(CheckKeyName(name));
  if (!IsZ85Key(public_key)) return InvalidArgumentError("not a Z85 key");
  return WriteNewFile(
      dir + "/" + name + ".key",
      "# xgdrl CURVE public key '" + name + "'\n" + PublicLine(public_key),
      0644);
}

StatusOr<CurveKeyPair> ReadCurveKeyPair(const std::string& path) {
  XG_ASSIGN_OR_RETURN(KeyFile file, ParseKeyFile(path));
  if (file.secret_key.empty()) {
    return InvalidArgumentError(path +
                                ": no secret-key line (give the .key_secret "
                                "file, not the public .key)");
  }
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & 0077) != 0) {
    return FailedPreconditionError(
        path + " holds a secret key but is readable by others (chmod 600 it)");
  }
  char derived[kZ85KeyChars + 1];
  if (zmq_curve_public(derived, file.secret_key.c_str()) != 0 ||
      file.public_key != derived) {
    return InvalidArgumentError(path +
                                ": its public key is not its secret key's");
  }
  return CurveKeyPair{file.public_key, file.secret_key};
}

StatusOr<std::string> ReadCurvePublicKey(const std::string& path) {
  XG_ASSIGN_OR_RETURN(KeyFile file, ParseKeyFile(path));
  return file.public_key;
}

StatusOr<std::set<std::string>> ReadAuthorizedKeys(const std::string& dir) {
  std::error_code error;
  std::filesystem::directory_iterator it(dir, error);
  if (error) {
    return NotFoundError("authorized clients directory " + dir + ": " +
                         error.message());
  }
  std::vector<std::string> paths;
  for (const auto& entry : it) {
    const std::string path = entry.path().string();
    if (entry.path().extension() == ".key") paths.push_back(path);
    if (paths.size() > kMaxAuthorizedKeys) {
      return OutOfRangeError(dir + " holds more than " +
                             std::to_string(kMaxAuthorizedKeys) + " keys");
    }
  }
  std::sort(paths.begin(), paths.end());
  std::set<std::string> keys;
  for (const std::string& path : paths) {
    XG_ASSIGN_OR_RETURN(std::string key, ReadCurvePublicKey(path));
    keys.insert(key);
  }
  if (keys.empty()) {
    return InvalidArgumentError("authorized clients directory " + dir +
                                " has no NAME.key file: no client could "
                                "connect");
  }
  return keys;
}

StatusOr<CurveSettings> EphemeralCurveSettings() {
  CurveSettings settings;
  XG_ASSIGN_OR_RETURN(settings.server, GenerateCurveKeyPair());
  XG_ASSIGN_OR_RETURN(settings.client, GenerateCurveKeyPair());
  settings.server_public_key = settings.server.public_key;
  settings.authorized.insert(settings.client.public_key);
  return settings;
}

StatusOr<std::optional<CurveSettings>> LoadCurveSettings(
    const proto::CurveConfig& curve) {
  const int set = !curve.server_key_file().empty() +
                  !curve.server_public_key_file().empty() +
                  !curve.client_key_file().empty() +
                  !curve.authorized_clients_dir().empty();
  if (set == 0) return std::optional<CurveSettings>();
  if (set != 4) {
    return InvalidArgumentError(
        "endpoints.curve: set all of server_key_file, server_public_key_file, "
        "client_key_file and authorized_clients_dir, or none");
  }
  CurveSettings settings;
  XG_ASSIGN_OR_RETURN(settings.server,
                      ReadCurveKeyPair(curve.server_key_file()));
  XG_ASSIGN_OR_RETURN(settings.server_public_key,
                      ReadCurvePublicKey(curve.server_public_key_file()));
  XG_ASSIGN_OR_RETURN(settings.client,
                      ReadCurveKeyPair(curve.client_key_file()));
  XG_ASSIGN_OR_RETURN(settings.authorized,
                      ReadAuthorizedKeys(curve.authorized_clients_dir()));
  return std::optional<CurveSettings>(std::move(settings));
}

bool IsLoopbackEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) {
    return true;
  }
  const std::string tcp = "tcp://";
  if (endpoint.rfind(tcp, 0) != 0) return false;
  const std::string rest = endpoint.substr(tcp.size());
  // A source address (tcp://src;dst) is the connect side's; servers bind.
  if (rest.find(';') != std::string::npos) return false;
  if (rest.rfind("[::1]:", 0) == 0 || rest.rfind("localhost:", 0) == 0) {
    return true;
  }
  if (rest.rfind("127.", 0) != 0) return false;
  // 127.a.b.c:port with numeric octets only (no "127.evil.example:port").
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos) return false;
  const std::string host = rest.substr(0, colon);
  int dots = 0;
  for (char c : host) {
    if (c == '.') {
      ++dots;
    } else if (c < '0' || c > '9') {
      return false;
    }
  }
  return dots == 3;
}

}  // namespace xgdrl::transport
