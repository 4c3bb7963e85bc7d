#include "server/app/errors.hpp"

#include <sstream>

namespace server::app {

std::string figure(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace server::app
