// Process exit codes shared by every ecoflight executable (documented in docs/deployment.md).
#pragma once

namespace ecoflight::exit_code {
inline constexpr int kOk = 0;           // finished normally
inline constexpr int kFailure = 1;      // runtime failure not covered below
inline constexpr int kUsage = 2;        // bad command-line flags
inline constexpr int kConfig = 3;       // config file missing, unreadable or invalid
}  // namespace ecoflight::exit_code
