#!/usr/bin/env bash
# Replaces include/morphage/OLD with a deprecated forwarding header to include/morphage/NEW.
# Usage: scripts/tools/make_forwarder.sh io/atomic_file.hpp core/atomic_file.hpp
set -euo pipefail
old="$1"; new="$2"
cat > "include/morphage/$old" <<HDR
/// \\file $(basename "$old")
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/$new> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/$old is deprecated: include <morphage/$new> (removed in 0.3)")
#endif
#include "morphage/$new"
HDR
