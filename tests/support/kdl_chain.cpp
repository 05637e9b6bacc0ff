#include "kdl_chain.hpp"
