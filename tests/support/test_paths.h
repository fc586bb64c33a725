#pragma once
// Where tests find their data and the viscell binary (set by tests/CMakeLists.txt).
#include <string>

namespace testing_paths {
inline std::string data(const std::string& rel) { return std::string(VISCELL_TEST_DATA) + "/" + rel; }
inline std::string shared(const std::string& rel) { return std::string(VISCELL_SHARED_DATA) + "/" + rel; }
inline std::string viscell() { return VISCELL_BINARY; }
}  // namespace testing_paths
