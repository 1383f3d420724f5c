// SPDX-License-Identifier: MIT
// Output files are written atomically: to a temporary file in the same folder, then renamed,
// so a failed or interrupted write leaves the old file or none, never half of one.
#pragma once
#include <functional>
#include <string>

namespace cr {

// Writes `bytes` to `path` atomically. Throws cr::Error(OutputError) naming the file and cause.
void writeFileAtomic(const std::string& path, const std::string& bytes);
// Calls write(tmp_path) to produce the file under a temporary name next to `path`, then renames
// it over `path`; removes the temporary file if `write` throws. For writers (OpenImageIO,
// OpenMesh) that want a file name rather than bytes. The temporary name keeps the extension.
void writeFileAtomicWith(const std::string& path,
                         const std::function<void(const std::string&)>& write);
// Creates the directory (and parents). Throws cr::Error(OutputError) when it cannot.
void ensureDirectory(const std::string& path);

// The whole file, read to its end rather than to a size asked for first: the buffer only holds
// bytes the file really has, and a directory or a pipe fails with a clear message. Throws
// cr::Error(BadInput) naming the file and the cause.
std::string readFileBytes(const std::string& path);
// Lower-case extension without the dot ("" when none).
std::string lowerExtension(const std::string& path);

}  // namespace cr
