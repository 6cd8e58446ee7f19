/* board_cfg.h - the core's config hook for the STM32F4 board
 * (-DRIG_CONFIG_HEADER="board_cfg.h", see firmware/core/rig_config.h).
 *
 * The hard limits stay the core's defaults; RIG_MAX_AXES is 1. RIG_ASSERT goes to board_panic()
 * instead of assert(), which would pull newlib's printf-based __assert_func
 * into the image.
 */
#ifndef BOARD_CFG_H
#define BOARD_CFG_H

/* One axis: a drive buffer per axis does not fit the board's RAM (README,
 * "The controller board"). */
#define RIG_MAX_AXES 1

void board_panic(void) __attribute__((noreturn));
#define RIG_ASSERT(x) ((x) ? (void)0 : board_panic())

#endif /* BOARD_CFG_H */
