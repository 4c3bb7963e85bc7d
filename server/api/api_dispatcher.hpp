#pragma once
/// @file
/// The application behind the Beast server: routes /api/* through the router (auth, handlers on
/// the I/O thread or on the job pool, problem+json in one place) and everything else to the static
/// UI; authenticates WebSocket upgrades (token + Origin).

#include "server/app/app_context.hpp"
#include "server/http/static_files.hpp"
#include "server/net/http_server.hpp"

namespace server::app {

class App : public net::Dispatcher {
 public:
  explicit App(AppContext& ctx);

  void dispatch(http::ApiRequest request, std::function<void(http::ApiResponse)> done) override;
  http::Principal authorize_stream(const http::ApiRequest& upgrade, std::string& selected_subprotocol) override;
  stream::StreamSink& stream_sink() override;

  /// Synchronous variant for in-process tests: runs job routes inline.
  http::ApiResponse handle(http::ApiRequest request);
  const http::Router& router() const { return router_; }
  /// The port the server is reachable on (for the Origin check); set after binding.
  void set_port(unsigned short port) { port_ = port; }

 private:
  AppContext& ctx_;
  http::Router router_;
  http::StaticFiles static_files_;
  unsigned short port_ = 0;
};

}  // namespace server::app
