// The only translation unit that includes Beast (compile time: the team shares two cores). The
// sessions live in net/detail/, included here only.
#include "server/net/http_server.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <iostream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>

#include "server/net/detail/beast_common.hpp"
#include "server/net/detail/http_session.hpp"

namespace server::net {

namespace beast = boost::beast;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using detail::fail;
using detail::HttpSession;

// ------------------------------------------------------------------------------------------------
struct HttpServer::Impl {
  Impl(HttpServerOptions o, Dispatcher& d)
      : options(std::move(o)), dispatcher(d), ioc(options.io_threads), acceptor(asio::make_strand(ioc)) {}

  void do_accept() {
    // Accept the next connection onto its own strand
    acceptor.async_accept(asio::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec != asio::error::operation_aborted) fail(ec, "accept");
        if (!acceptor.is_open()) return;
      } else {
        std::make_shared<HttpSession>(std::move(socket), options, dispatcher, body_pool)->run();
      }
      do_accept();
    });
  }

  HttpServerOptions options;
  Dispatcher& dispatcher;
  asio::io_context ioc;
  tcp::acceptor acceptor;
  // Produces streamed response bodies (blocking storage reads) off the I/O threads. Declared after
  // ioc: tasks still queued here hold sessions, which must be destroyed while ioc exists.
  asio::thread_pool body_pool{1};
  static constexpr int kBodyThreadNice = 10;
  std::vector<std::thread> threads;
  unsigned short bound_port = 0;
};

HttpServer::HttpServer(HttpServerOptions options, Dispatcher& dispatcher)
    : impl_(std::make_unique<Impl>(std::move(options), dispatcher)) {}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
  auto& im = *impl_;
  beast::error_code ec;
  const auto address = asio::ip::make_address(im.options.bind_address, ec);
  if (ec) throw std::runtime_error("bind address '" + im.options.bind_address + "' is not an IP address");
  const tcp::endpoint endpoint{address, im.options.port};
  im.acceptor.open(endpoint.protocol(), ec);
  if (!ec) im.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) im.acceptor.bind(endpoint, ec);
  if (!ec) im.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("cannot listen on " + im.options.bind_address + ":" +
                             std::to_string(im.options.port) + ": " + ec.message());
  im.bound_port = im.acceptor.local_endpoint().port();
  // The body thread reads storage and formats text for big answers: it yields the CPU to the I/O
  // threads, which carry trips and rig commands (the read pool's workers run at the same nice).
  asio::post(im.body_pool, [] {
    // Linux: the nice value of this one thread (the read pool's workers set theirs in jobs/).
    if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), Impl::kBodyThreadNice) != 0)
      std::cerr << "bc-server: could not lower the body thread's priority\n";
  });
  im.do_accept();
  const int n = im.options.io_threads < 1 ? 1 : im.options.io_threads;
  for (int i = 0; i < n; ++i) im.threads.emplace_back([&im] { im.ioc.run(); });
}

unsigned short HttpServer::port() const { return impl_->bound_port; }

void HttpServer::stop() {
  if (!impl_) return;
  auto& im = *impl_;
  // Stop the I/O threads first; then nothing else touches the acceptor and it can be closed here.
  im.ioc.stop();
  for (auto& t : im.threads)
    if (t.joinable()) t.join();
  im.threads.clear();
  im.body_pool.stop();
  im.body_pool.join();
  beast::error_code ec;
  im.acceptor.close(ec);
}

}  // namespace server::net
