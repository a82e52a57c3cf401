#include "crvios/host/number_text.hpp"

#include <sstream>

namespace crvios {

std::string number_text(double x) {
  std::ostringstream s;
  s.precision(10);
  s << x;
  return s.str();
}

}  // namespace crvios
