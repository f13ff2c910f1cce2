#include "server/unix_socket.h"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "server/output.h"

namespace trowel::server {

SocketState ProbeUnixSocket(const std::string& path, std::string* detail) {
  struct stat info {};
  if (::lstat(path.c_str(), &info) != 0) {
    if (errno == ENOENT) return SocketState::kAbsent;
    if (detail) *detail = std::string("lstat(): ") + std::strerror(errno);
    return SocketState::kUnknown;
  }
  if (!S_ISSOCK(info.st_mode)) return SocketState::kNotASocket;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.size() >= sizeof address.sun_path) {
    if (detail) *detail = "path too long for a Unix socket address";
    return SocketState::kUnknown;
  }
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    if (detail) *detail = std::string("socket(): ") + std::strerror(errno);
    return SocketState::kUnknown;
  }
  const int rc = ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address);
  const int error = errno;
  ::close(fd);
  if (rc == 0) return SocketState::kLive;
  if (error == ECONNREFUSED) return SocketState::kStale;
  if (error == ENOENT) return SocketState::kAbsent;  // removed meanwhile
  if (detail) *detail = std::string("connect(): ") + std::strerror(error);
  return SocketState::kUnknown;
}

void PrepareSocketPath(const std::string& path, bool* removed_stale) {
  if (removed_stale) *removed_stale = false;
  if (path.empty()) throw cli::CommandError("--socket: give a path");
  if (path.size() >= sizeof(sockaddr_un{}.sun_path))
    throw cli::CommandError("unix:" + path + ": the path is longer than a Unix socket address (" +
                            std::to_string(sizeof(sockaddr_un{}.sun_path) - 1) + " bytes)");
  // bind() needs to create the file: say so here rather than through gRPC's log.
  const auto slash = path.rfind('/');
  const std::string directory =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  if (::access(directory.c_str(), W_OK | X_OK) != 0)
    throw cli::CommandError("unix:" + path + ": cannot create a socket in " + directory + ": " +
                            std::strerror(errno));
  std::string detail;
  switch (ProbeUnixSocket(path, &detail)) {
    case SocketState::kAbsent:
      return;
    case SocketState::kLive:
      throw cli::CommandError("unix:" + path +
                              ": another server is answering on this socket; not starting");
    case SocketState::kNotASocket:
      throw cli::CommandError("unix:" + path + ": exists and is not a socket; not touching it");
    case SocketState::kUnknown:
      throw cli::CommandError("unix:" + path + ": cannot tell whether a server is alive on it (" +
                              detail + "); not starting");
    case SocketState::kStale:
      if (::unlink(path.c_str()) != 0 && errno != ENOENT)
        throw cli::CommandError("unix:" + path +
                                ": cannot remove the stale socket: " + std::strerror(errno));
      if (removed_stale) *removed_stale = true;
      return;
  }
}

std::pair<unsigned long long, unsigned long long> FileIdentity(const std::string& path) {
  struct stat info {};
  if (::lstat(path.c_str(), &info) != 0) return {0, 0};
  return {static_cast<unsigned long long>(info.st_dev),
          static_cast<unsigned long long>(info.st_ino)};
}

}  // namespace trowel::server
