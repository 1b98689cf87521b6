/**
 * @file server.hpp
 * @brief plc-view's HTTP server (cpp-httplib): the page's static files, the
 * scene, the timeline of a log, the live samples of a bus as Server-Sent
 * Events. Bound to 127.0.0.1 only.
 */
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace view {

/// The HTTP side of plc-view. One instance; publish() and stop() may be called from any thread.
class Server {
 public:
  Server();
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;
  Server(Server&&) = delete;
  Server& operator=(Server&&) = delete;

  /**
   * @brief Bind 127.0.0.1:@p port (a port another socket holds is refused:
   * no SO_REUSEPORT) and serve the files of @p www under `/`.
   * @return false with @p error
   */
  [[nodiscard]] bool bind(int port, const std::string& www, std::string& error);

  /// `GET /api/scene`.
  void set_scene(std::string json);
  /// `GET /api/timeline` of a log: the whole recording.
  void set_timeline(std::string json);
  /// A bus: `GET /api/stream` (SSE) and `GET /api/timeline` from the last @p keep samples.
  void enable_stream(std::size_t keep);
  /// One sample of a bus, to every stream and the recent timeline.
  void publish(std::string sample_json);

  /// Serve until stop(). @return false when serving failed
  [[nodiscard]] bool run();
  /// End run() and every stream.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace view
