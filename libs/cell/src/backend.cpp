#include "trackpick/cell/backend.hpp"

// The interface is header-only; this unit checks that it compiles on its own.
