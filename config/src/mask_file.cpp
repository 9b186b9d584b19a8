#include "booth/config/mask_file.hpp"
