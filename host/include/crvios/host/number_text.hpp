// A number as the host writes it into logs and messages: 10 significant
// digits, shortest form ("150", "0.25", "1e-05"), so that a run log shows a
// parameter the way a profile wrote it.
#pragma once

#include <string>

namespace crvios {

std::string number_text(double x);

}  // namespace crvios
