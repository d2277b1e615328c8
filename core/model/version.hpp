// Provenance strings stamped at build time (cmake/write_version.cmake).
#pragma once

namespace qusi {
const char* code_version() noexcept;  ///< project version + git describe
const char* compiler_id() noexcept;   ///< compiler and version
const char* build_flags() noexcept;   ///< build type and flags
}  // namespace qusi
