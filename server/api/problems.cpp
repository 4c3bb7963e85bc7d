#include "server/api/problems.hpp"

#include <iostream>

#include "config/loader/machine_config.hpp"
#include "db/errors.hpp"
#include "rt/design/design_error.hpp"
#include "server/app/errors.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/job_pool.hpp"

namespace server::api {

http::ApiResponse problem_for(std::exception_ptr error, const std::string& instance) {
  using http::problem_response;
  try {
    std::rethrow_exception(error);
  } catch (const app::FieldError& e) {
    return problem_response(e.kind() == app::FieldError::Kind::malformed ? 400 : 422, e.what(), e.field(), instance);
  } catch (const app::NotFound& e) {
    return problem_response(404, e.what(), e.field(), instance);
  } catch (const app::Busy& e) {
    return problem_response(409, e.what(), e.field(), instance);
  } catch (const app::WrongState& e) {
    return problem_response(409, e.what(), e.field(), instance);
  } catch (const app::Rejected& e) {
    return problem_response(422, e.what(), e.field(), instance);
  } catch (const app::Unavailable& e) {
    return problem_response(503, e.what(), e.field(), instance);
  } catch (const jobs::JobStopped& e) {
    return problem_response(e.why() == jobs::JobStopped::Why::cancelled ? 409 : 504, e.what(), "", instance);
  } catch (const app::NotTaken& e) {
    return problem_response(504, e.what(), e.field(), instance, {{"state", e.rig_state()}});
  } catch (const rt::design::DesignError& e) {
    return problem_response(422, e.what(), e.field(), instance);
  } catch (const cfg::ConfigError& e) {
    return problem_response(422, e.what(), e.key(), instance);
  } catch (const db::NotFound& e) {
    return problem_response(404, e.what(), "", instance);
  } catch (const db::Conflict& e) {
    return problem_response(409, e.what(), "", instance);
  } catch (const db::StorageError& e) {
    std::cerr << "bc-server: storage error on " << instance << ": " << e.what() << "\n";
    return problem_response(503, std::string("storage unavailable: ") + e.what(), "", instance);
  } catch (...) {
    return http::problem_from_exception(std::current_exception(), instance);
  }
}

}  // namespace server::api
