#include "booth/core/simplify.hpp"
