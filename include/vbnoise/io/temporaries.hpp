// The temporary files a process holds beside its outputs, for a fatal signal's handler.
#pragma once

namespace vbnoise::io {

/// Removes every temporary file that the writers of this process hold now (an output being
/// written beside its target, staged outputs not yet renamed), so that a process killed by a
/// signal leaves no hidden file beside its outputs. Async-signal-safe: it only reads fixed
/// slots and calls unlink(2). Each writer records its temporary when it creates it and forgets
/// it once renamed or removed; a temporary whose path is 4096 bytes or longer is not recorded.
void remove_temporaries_now() noexcept;

}  // namespace vbnoise::io
