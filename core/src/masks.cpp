#include "booth/core/masks.hpp"
