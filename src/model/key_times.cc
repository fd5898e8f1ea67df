#include "skelpipe/model/key_times.h"

#include <utility>

namespace skelpipe {

void KeyTimes::assign(std::vector<double> times) {
  if (times.empty()) times_.reset();
  else times_ = std::make_shared<std::vector<double>>(std::move(times));
  refresh_view();
}

std::vector<double>& KeyTimes::own() {
  if (!times_) times_ = std::make_shared<std::vector<double>>();
  else if (times_.use_count() > 1) times_ = std::make_shared<std::vector<double>>(*times_);
  return *times_;
}

const std::vector<double>& KeyTimes::no_times() {
  static const std::vector<double> none;
  return none;
}

}  // namespace skelpipe
