#include "booth/core/topology.hpp"
