// A servo file reaching into the simulator: check_layering must refuse it.
#include "servo/moments.h"
#include "sim/mesh/mesh.h"
