/* lslam live: the onboard process (tools/live.c). */
#ifndef LSLAM_TOOLS_LIVE_H
#define LSLAM_TOOLS_LIVE_H

int cmd_live(int argc, char **argv);

#endif
