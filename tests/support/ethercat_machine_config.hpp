#pragma once
// The segment of config/ethercat.json, built in code so unit tests do not depend on the JSON loader.
#include "rt/bus/ethercat/config.hpp"

namespace ecat_test {
rt::bus::ethercat::EthercatConfig machine_config();
}
