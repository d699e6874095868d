/**
 * @file lslam.h
 * @brief Umbrella header of the lslam core: L-SLAM and FastSLAM 1.0 / 2.0 in fixed memory.
 */
#ifndef LSLAM_LSLAM_H
#define LSLAM_LSLAM_H

#include "lslam/config.h"
#include "lslam/filter.h"
#include "lslam/model.h"
#include "lslam/model3.h"
#include "lslam/rng.h"
#include "lslam/types.h"

#define LSLAM_VERSION_STRING "0.1.0"

#endif
