// An adapter header passing a MuJoCo type on: check_layering must refuse it.
#include <mujoco/mujoco.h>
