// WebSocket clients for the server tests and bench (Boost.Beast, async reads
// on a small thread pool): each records the frame ids it received and the
// publish → receive latency of each mesh message from its header stamps.
// A "stalled" client completes the handshake and then never reads, like a
// browser tab frozen by the debugger.
#pragma once

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "core/status.h"
#include "server/ws_frame.h"

namespace hullcast::server::testing {

struct WsClientRecord {
  std::vector<uint64_t> frame_ids;
  std::vector<double> publish_to_client_ms;  // stamps[kPublished] → receipt
  std::vector<size_t> bytes;
  uint64_t text_messages = 0;
  uint64_t bad_messages = 0;
  std::string last_text;
  bool closed = false;
};

class WsClientPool {
 public:
  explicit WsClientPool(int threads = 2) : work_(boost::asio::make_work_guard(ioc_)) {
    for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { ioc_.run(); });
  }
  ~WsClientPool() { Shutdown(); }

  void Shutdown() {
    if (threads_.empty()) return;
    for (auto& c : clients_)
      boost::asio::post(c->ws.get_executor(), [c] {
        boost::beast::error_code ec;
        boost::beast::get_lowest_layer(c->ws).socket().close(ec);
      });
    work_.reset();
    ioc_.stop();
    for (auto& t : threads_) t.join();
    threads_.clear();
  }

  // Connects, upgrades to /ws?encoding=..., and starts reading (unless
  // stalled). recv_buffer > 0 sets SO_RCVBUF (a stalled client then fills up
  // after a few frames instead of megabytes). Returns the client index.
  Result<size_t> Add(uint16_t port, const std::string& encoding = "raw", bool stalled = false, int recv_buffer = 0) {
    namespace net = boost::asio;
    using tcp = net::ip::tcp;
    auto c = std::make_shared<Client>(net::make_strand(ioc_));
    try {
      auto& sock = boost::beast::get_lowest_layer(c->ws).socket();
      sock.open(tcp::v4());
      if (recv_buffer > 0) sock.set_option(net::socket_base::receive_buffer_size(recv_buffer));
      sock.set_option(tcp::no_delay(true));
      sock.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
      c->ws.read_message_max(256 << 20);
      c->ws.handshake("127.0.0.1:" + std::to_string(port), "/ws?encoding=" + encoding);
    } catch (const boost::system::system_error& e) {
      return UnavailableError(std::string("ws client: ") + e.what());
    }
    const size_t index = clients_.size();
    clients_.push_back(c);
    if (!stalled) boost::asio::post(c->ws.get_executor(), [c] { Read(c); });
    return index;
  }

  // Closes client i's socket (a stalled client "goes away").
  void Close(size_t i) {
    auto c = clients_[i];
    boost::asio::post(c->ws.get_executor(), [c] {
      boost::beast::error_code ec;
      boost::beast::get_lowest_layer(c->ws).socket().close(ec);
    });
  }
  size_t size() const { return clients_.size(); }
  WsClientRecord Snapshot(size_t i) const {
    std::lock_guard lock(clients_[i]->mutex);
    return clients_[i]->record;
  }
  size_t MeshCount(size_t i) const {
    std::lock_guard lock(clients_[i]->mutex);
    return clients_[i]->record.frame_ids.size();
  }

 private:
  struct Client {
    template <typename Executor>
    explicit Client(Executor ex) : ws(ex) {}
    boost::beast::websocket::stream<boost::beast::tcp_stream> ws;
    boost::beast::flat_buffer buffer;
    mutable std::mutex mutex;
    WsClientRecord record;
  };

  static void Read(std::shared_ptr<Client> c) {
    c->ws.async_read(c->buffer, [c](boost::beast::error_code ec, size_t) {
      const int64_t now = WallNanos();
      if (ec) {
        std::lock_guard lock(c->mutex);
        c->record.closed = true;
        return;
      }
      const auto data = c->buffer.cdata();
      const std::string_view bytes(static_cast<const char*>(data.data()), data.size());
      {
        std::lock_guard lock(c->mutex);
        if (!c->ws.got_binary()) {
          ++c->record.text_messages;
          // JSON mesh frames (?encoding=json): frame id and publish stamp from the text.
          if (bytes.rfind("{\"type\":\"mesh\"", 0) == 0) {
            unsigned long long id = 0;
            long long published = 0;
            const std::string head(bytes.substr(0, 512));
            const size_t p = head.find("\"published\":");
            if (std::sscanf(head.c_str(), "{\"type\":\"mesh\",\"frame_id\":%llu", &id) == 1 &&
                p != std::string::npos && std::sscanf(head.c_str() + p + 12, "%lld", &published) == 1) {
              c->record.frame_ids.push_back(id);
              c->record.bytes.push_back(bytes.size());
              if (published > 0) c->record.publish_to_client_ms.push_back((now - published) * 1e-6);
            } else {
              ++c->record.bad_messages;
            }
          } else {
            c->record.last_text = std::string(bytes);
          }
        } else if (bytes.substr(0, 4) == "HCMF") {
          auto h = DecodeWsMeshHeader(bytes);
          if (!h.ok()) {
            ++c->record.bad_messages;
          } else {
            c->record.frame_ids.push_back(h.value().frame_id);
            c->record.bytes.push_back(bytes.size());
            const int64_t published = h.value().stamps[int(WsStamp::kPublished)];
            if (published > 0) c->record.publish_to_client_ms.push_back((now - published) * 1e-6);
          }
        }
      }
      c->buffer.consume(c->buffer.size());
      Read(c);
    });
  }

  boost::asio::io_context ioc_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_;
  std::vector<std::thread> threads_;
  std::vector<std::shared_ptr<Client>> clients_;
};

}  // namespace hullcast::server::testing
