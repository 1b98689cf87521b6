/**
 * @file server.cpp
 * @brief plc-view's HTTP server on cpp-httplib (server.hpp).
 */
#include "sim/view/server.hpp"

#include <sys/socket.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <utility>

// Debian's compiled cpp-httplib (libcpp-httplib-dev); its flags: view.mk.
#include <httplib.h>

namespace view {
namespace {

/// How long an idle stream waits before it sends a keep-alive comment.
constexpr std::chrono::seconds kKeepAlive{2};

}  // namespace

struct Server::Impl {
  httplib::Server http;
  std::mutex mutex;
  std::condition_variable changed;
  std::string scene;
  std::string timeline;
  bool streaming{false};
  bool stopping{false};
  std::size_t keep{0U};
  std::deque<std::string> recent;  ///< the last `keep` samples
  std::uint64_t published{0U};     ///< samples published so far

  std::string recent_timeline() {
    std::string out = "{\"samples\":[";
    for (std::size_t i = 0U; i < recent.size(); ++i) {
      out += i == 0U ? "" : ",\n";
      out += recent[i];
    }
    out += "]}";
    return out;
  }

  /// One step of a stream: the samples published after @p next, or a
  /// keep-alive. @return false to end the stream
  bool stream_step(std::uint64_t& next, httplib::DataSink& sink) {
    std::string chunk;
    {
      std::unique_lock<std::mutex> lock(mutex);
      (void)changed.wait_for(lock, kKeepAlive, [&] { return stopping || published > next; });
      if (stopping) {
        return false;
      }
      if (published > next) {
        // A client that fell behind by more than the kept samples skips the rest.
        const std::uint64_t oldest = published - recent.size();
        next = next < oldest ? oldest : next;
        for (std::uint64_t i = next; i < published; ++i) {
          chunk += "data: ";
          chunk += recent[static_cast<std::size_t>(i - oldest)];
          chunk += "\n\n";
        }
        next = published;
      } else {
        chunk = ": keep-alive\n\n";
      }
    }
    return sink.write(chunk.data(), chunk.size());
  }
};

Server::Server() : impl_{std::make_unique<Impl>()} {}
Server::~Server() = default;

bool Server::bind(int port, const std::string& www, std::string& error) {
  Impl& s = *impl_;
  // httplib's default sets SO_REUSEPORT, with which a second server could
  // bind a port already served: only SO_REUSEADDR (a restart may reuse a
  // port whose old connections linger in TIME_WAIT).
  s.http.set_socket_options([](int sock) {
    int yes = 1;
    (void)::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  if (!s.http.set_mount_point("/", www)) {
    error = "--www " + www + ": not a directory";
    return false;
  }
  s.http.Get("/api/scene", [this](const httplib::Request& /*req*/, httplib::Response& res) {
    const std::lock_guard<std::mutex> lock(impl_->mutex);
    res.set_content(impl_->scene, "application/json");
  });
  s.http.Get("/api/timeline", [this](const httplib::Request& /*req*/, httplib::Response& res) {
    const std::lock_guard<std::mutex> lock(impl_->mutex);
    res.set_content(impl_->streaming ? impl_->recent_timeline() : impl_->timeline,
                    "application/json");
  });
  s.http.Get("/api/stream", [this](const httplib::Request& /*req*/, httplib::Response& res) {
    std::uint64_t next = 0U;
    {
      const std::lock_guard<std::mutex> lock(impl_->mutex);
      if (!impl_->streaming) {
        res.status = 404;
        res.set_content("no stream: the source is a log\n", "text/plain");
        return;
      }
      next = impl_->published;
    }
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider(
        "text/event-stream", [this, next](std::size_t /*offset*/, httplib::DataSink& sink) mutable {
          return impl_->stream_step(next, sink);
        });
  });
  if (!s.http.bind_to_port("127.0.0.1", port)) {
    error = "cannot listen on 127.0.0.1:" + std::to_string(port) +
            " (in use by another program, or not permitted)";
    return false;
  }
  return true;
}

void Server::set_scene(std::string json) {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->scene = std::move(json);
}

void Server::set_timeline(std::string json) {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->timeline = std::move(json);
}

void Server::enable_stream(std::size_t keep) {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->streaming = true;
  impl_->keep = keep == 0U ? 1U : keep;
}

void Server::publish(std::string sample_json) {
  {
    const std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->recent.push_back(std::move(sample_json));
    while (impl_->recent.size() > impl_->keep) {
      impl_->recent.pop_front();
    }
    ++impl_->published;
  }
  impl_->changed.notify_all();
}

bool Server::run() {
  return impl_->http.listen_after_bind();
}

void Server::stop() {
  {
    const std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->changed.notify_all();
  impl_->http.stop();
}

}  // namespace view
