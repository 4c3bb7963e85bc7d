#pragma once
/// @file
/// What the Beast server hands every request to: /api/* through the router (auth, handlers on the
/// I/O thread or on the job pool, problem+json through problems.hpp) and everything else to the
/// static UI; authenticates WebSocket upgrades (token + Origin).

#include "server/app/app_context.hpp"
#include "server/http/router.hpp"
#include "server/http/static_files.hpp"
#include "server/net/http_server.hpp"

namespace server::api {

class ApiDispatcher : public net::Dispatcher {
 public:
  explicit ApiDispatcher(app::AppContext& ctx);

  void dispatch(http::ApiRequest request, std::function<void(http::ApiResponse)> done) override;
  http::Principal authorize_stream(const http::ApiRequest& upgrade, std::string& selected_subprotocol) override;
  stream::StreamSink& stream_sink() override;

  /// Synchronous variant for in-process tests: runs job routes inline.
  http::ApiResponse handle(http::ApiRequest request);
  const http::Router& router() const { return router_; }
  /// The port the server is reachable on (for the Origin check); set after binding.
  void set_port(unsigned short port) { port_ = port; }

 private:
  app::AppContext& ctx_;
  http::Router router_;
  http::StaticFiles static_files_;
  unsigned short port_ = 0;
};

}  // namespace server::api
