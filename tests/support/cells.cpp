#include "tests/support/cells.hpp"

#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "firmware/config/config_loader.hpp"

namespace testcells {

const plc::CellConfig& shipped() {
  static plc::CellConfig cell{};
  static bool loaded = false;
  if (!loaded) {
    const auto file = plc::load_cell_file(kShippedCell);
    if (!file) {
      std::fprintf(stderr, "fixture: %s\n", file.error().message.data());
      std::abort();
    }
    cell = file.value();
    loaded = true;
  }
  return cell;
}

double deg(double degrees) {
  return degrees * (std::numbers::pi / 180.0);
}

}  // namespace testcells
