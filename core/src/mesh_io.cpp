#include "booth/core/mesh_io.hpp"
