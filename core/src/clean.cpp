#include "booth/core/clean.hpp"
