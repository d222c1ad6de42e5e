/* Benchmark shim around the C code lcm-gen -c emits for bot_core.robot_state_t:
 * one message filled exactly like the Rust benchmark fills its own. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "bot_core_robot_state_t.h"

static bot_core_robot_state_t msg;

void c_bench_init(int n)
{
    memset(&msg, 0, sizeof msg);
    msg.utime = 1234567;
    msg.pose.translation.x = 0.1;
    msg.pose.translation.z = 0.93;
    msg.pose.rotation.w = 1.0;
    msg.twist.linear_velocity.x = 0.2;
    msg.num_joints = (int16_t)n;
    msg.joint_name = calloc(n, sizeof(char *));
    msg.joint_position = calloc(n, sizeof(float));
    msg.joint_velocity = calloc(n, sizeof(float));
    msg.joint_effort = calloc(n, sizeof(float));
    for (int i = 0; i < n; i++) {
        char name[32];
        snprintf(name, sizeof name, "joint_%d", i);
        msg.joint_name[i] = strdup(name);
        msg.joint_position[i] = 0.1f * (float)i;
        msg.joint_velocity[i] = -0.01f * (float)i;
        msg.joint_effort[i] = 2.0f * (float)i;
    }
    msg.force_torque.l_foot_force_z = 900.0f;
    msg.force_torque.r_foot_force_z = 890.0f;
}

int c_bench_encoded_size(void)
{
    return bot_core_robot_state_t_encoded_size(&msg);
}

int c_bench_encode(uint8_t *buf, int maxlen)
{
    return bot_core_robot_state_t_encode(buf, 0, maxlen, &msg);
}

/* Decode into a fresh message and free it again, as a receiver would. */
int c_bench_decode(const uint8_t *buf, int len)
{
    bot_core_robot_state_t out;
    int r = bot_core_robot_state_t_decode(buf, 0, len, &out);
    if (r >= 0)
        bot_core_robot_state_t_decode_cleanup(&out);
    return r;
}
