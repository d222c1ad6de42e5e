/* The whole public C API of Debian's liblcm: lcm_t and the event log. */
#include <lcm/lcm.h>
