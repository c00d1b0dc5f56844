// GetCartesianPath round trips from a compiled client on rcl, the layer rclcpp's clients (and
// so MoveGroupInterface::computeCartesianPath) are built on: the response is taken into C
// structs by the middleware's typesupport, as a C++ client takes it, without the ~10 ms a
// Python client spends making 1,002 trajectory points into Python objects.
//
// Usage: path_client SERVICE_A SERVICE_B PAIRS FRAME LINK GROUP MAX_STEP
//            JOINT=VALUE ... -- X Y Z QX QY QZ QW
// Calls A and B alternately, ABBA (neither always first), PAIRS pairs after two warm-up calls
// each, and prints one line per pair: "pair <ms A> <ms B> <points A> <fraction A> <error code
// A>". Exit
// status 1 with a message on stderr when a service does not answer.
// Built and run by bench_path.py (bench/README.md).

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <geometry_msgs/msg/detail/pose__functions.h>
#include <moveit_msgs/srv/get_cartesian_path.h>
#include <rcl/error_handling.h>
#include <rcl/graph.h>
#include <rcl/rcl.h>
#include <rosidl_runtime_c/primitives_sequence_functions.h>
#include <rosidl_runtime_c/string_functions.h>

#define CHECK(call)                                                         \
  do {                                                                      \
    if ((call) != RCL_RET_OK) {                                             \
      fprintf(stderr, "path_client: %s failed: %s\n", #call,                \
              rcl_get_error_string().str);                                  \
      exit(1);                                                              \
    }                                                                       \
  } while (0)

static double now_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

typedef struct {
  rcl_client_t client;
  rcl_wait_set_t wait_set;
} Caller;

// One request and its response: the round trip in ms, or exit(1) after 30 s.
static double call(Caller* c, rcl_context_t* context,
                   const moveit_msgs__srv__GetCartesianPath_Request* req,
                   moveit_msgs__srv__GetCartesianPath_Response* res) {
  (void)context;
  int64_t seq;
  double t0 = now_ms();
  CHECK(rcl_send_request(&c->client, req, &seq));
  for (;;) {
    CHECK(rcl_wait_set_clear(&c->wait_set));
    CHECK(rcl_wait_set_add_client(&c->wait_set, &c->client, NULL));
    rcl_ret_t r = rcl_wait(&c->wait_set, RCL_S_TO_NS(30));
    if (r == RCL_RET_TIMEOUT) {
      fprintf(stderr, "path_client: %s did not answer in 30 s\n",
              rcl_client_get_service_name(&c->client));
      exit(1);
    }
    if (r != RCL_RET_OK) CHECK(r);
    rmw_service_info_t info;
    r = rcl_take_response_with_info(&c->client, &info, res);
    if (r == RCL_RET_CLIENT_TAKE_FAILED) continue;
    CHECK(r);
    if (info.request_id.sequence_number == seq) return now_ms() - t0;
  }
}

static void wait_for(rcl_node_t* node, Caller* c) {
  for (int i = 0; i < 6000; ++i) {
    bool ok = false;
    CHECK(rcl_service_server_is_available(node, &c->client, &ok));
    if (ok) return;
    struct timespec d = {0, 10 * 1000 * 1000};
    nanosleep(&d, NULL);
  }
  fprintf(stderr, "path_client: %s not available in 60 s\n",
          rcl_client_get_service_name(&c->client));
  exit(1);
}

int main(int argc, char** argv) {
  if (argc < 9) {
    fprintf(stderr, "usage: %s A B PAIRS FRAME LINK GROUP MAX_STEP JOINT=VALUE ... -- "
            "X Y Z QX QY QZ QW\n", argv[0]);
    return 2;
  }
  int pairs = atoi(argv[3]);
  int sep = 8;
  while (sep < argc && strcmp(argv[sep], "--") != 0) ++sep;
  if (sep + 8 != argc) {
    fprintf(stderr, "path_client: expected 7 pose values after --\n");
    return 2;
  }
  rcl_allocator_t alloc = rcl_get_default_allocator();
  rcl_init_options_t init_options = rcl_get_zero_initialized_init_options();
  CHECK(rcl_init_options_init(&init_options, alloc));
  rcl_context_t context = rcl_get_zero_initialized_context();
  CHECK(rcl_init(0, NULL, &init_options, &context));
  rcl_node_t node = rcl_get_zero_initialized_node();
  rcl_node_options_t node_options = rcl_node_get_default_options();
  CHECK(rcl_node_init(&node, "bench_path_c_client", "", &context, &node_options));

  const rosidl_service_type_support_t* ts =
      ROSIDL_GET_SRV_TYPE_SUPPORT(moveit_msgs, srv, GetCartesianPath);
  Caller callers[2];
  for (int k = 0; k < 2; ++k) {
    callers[k].client = rcl_get_zero_initialized_client();
    rcl_client_options_t options = rcl_client_get_default_options();
    CHECK(rcl_client_init(&callers[k].client, &node, ts, argv[1 + k], &options));
    callers[k].wait_set = rcl_get_zero_initialized_wait_set();
    CHECK(rcl_wait_set_init(&callers[k].wait_set, 0, 0, 0, 1, 0, 0, &context, alloc));
    wait_for(&node, &callers[k]);
  }

  // the request as MoveGroupInterface::computeCartesianPath fills it
  // __init leaves fields without a default value as they are: zero them first, as
  // rclcpp's value-initialized messages are
  moveit_msgs__srv__GetCartesianPath_Request req;
  memset(&req, 0, sizeof req);
  moveit_msgs__srv__GetCartesianPath_Request__init(&req);
  rosidl_runtime_c__String__assign(&req.header.frame_id, argv[4]);
  rosidl_runtime_c__String__assign(&req.link_name, argv[5]);
  rosidl_runtime_c__String__assign(&req.group_name, argv[6]);
  req.max_step = atof(argv[7]);
  req.jump_threshold = 0.0;
  req.avoid_collisions = true;
  int joints = sep - 8;
  sensor_msgs__msg__JointState* js = &req.start_state.joint_state;
  rosidl_runtime_c__String__Sequence__init(&js->name, joints);
  rosidl_runtime_c__double__Sequence__init(&js->position, joints);
  for (int i = 0; i < joints; ++i) {
    char* eq = strchr(argv[8 + i], '=');
    if (!eq) {
      fprintf(stderr, "path_client: %s: expected JOINT=VALUE\n", argv[8 + i]);
      return 2;
    }
    *eq = '\0';
    rosidl_runtime_c__String__assign(&js->name.data[i], argv[8 + i]);
    js->position.data[i] = atof(eq + 1);
  }
  geometry_msgs__msg__Pose__Sequence__init(&req.waypoints, 1);
  geometry_msgs__msg__Pose* p = &req.waypoints.data[0];
  double* v[7] = {&p->position.x, &p->position.y, &p->position.z, &p->orientation.x,
                  &p->orientation.y, &p->orientation.z, &p->orientation.w};
  for (int i = 0; i < 7; ++i) *v[i] = atof(argv[sep + 1 + i]);

  moveit_msgs__srv__GetCartesianPath_Response res;
  memset(&res, 0, sizeof res);
  moveit_msgs__srv__GetCartesianPath_Response__init(&res);
  for (int k = 0; k < 2; ++k)        // the first two calls warm the caches
    for (int w = 0; w < 2; ++w) call(&callers[k], &context, &req, &res);
  for (int i = 0; i < pairs; ++i) {
    double ms[2];
    size_t points = 0;
    double fraction = 0.0;
    int code = 0;
    for (int j = 0; j < 2; ++j) {
      int k = (i % 2 == 0) ? j : 1 - j;
      ms[k] = call(&callers[k], &context, &req, &res);
      if (k == 0) {
        points = res.solution.joint_trajectory.points.size;
        fraction = res.fraction;
        code = res.error_code.val;
      }
    }
    printf("pair %.4f %.4f %zu %.6f %d\n", ms[0], ms[1], points, fraction, code);
    fflush(stdout);
  }
  moveit_msgs__srv__GetCartesianPath_Response__fini(&res);
  moveit_msgs__srv__GetCartesianPath_Request__fini(&req);
  for (int k = 0; k < 2; ++k) {
    CHECK(rcl_wait_set_fini(&callers[k].wait_set));
    CHECK(rcl_client_fini(&callers[k].client, &node));
  }
  CHECK(rcl_node_fini(&node));
  CHECK(rcl_shutdown(&context));
  CHECK(rcl_context_fini(&context));
  return 0;
}
