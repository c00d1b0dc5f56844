// dh_kinematics._native: the compiled kernels' CPython binding (C API + NumPy C API).
//
// One file per area, each mirrored by one Python facade in dh_kinematics.kernels:
// bind_transforms.cpp (kernels.transforms), bind_chain.cpp (kernels.chain), bind_stream.cpp
// (kernels.stream), bind_stream_loop.cpp (kernels.stream_loop), bind_ik.cpp,
// bind_ik_numeric.cpp and bind_ik_plan.cpp (kernels.ik), bind_collision.cpp
// (kernels.collision);
// their shared argument parsing is args.hpp. This
// file creates the module and adds each area's functions and constants.
#define DHK_MODULE_TU
#include "bind/args.hpp"
#include "bind/ik_result.hpp"

namespace {

PyModuleDef module = {PyModuleDef_HEAD_INIT, "_native",
                      "Compiled kernels of dh_kinematics (C++17, CPython and NumPy C API).", -1,
                      nullptr, nullptr, nullptr, nullptr, nullptr};

}  // namespace

PyMODINIT_FUNC PyInit__native(void) {
  using namespace dhk::bind;
  import_array();
  if (PyType_Ready(&dhk::ik_result_base_type) < 0) return nullptr;
  PyObject* m = PyModule_Create(&module);
  if (!m) return nullptr;
  for (PyMethodDef* methods :
       {transforms_methods, chain_methods, stream_methods, stream_loop_methods, ik_methods,
        ik_numeric_methods, ik_plan_methods, collision_methods})
    if (PyModule_AddFunctions(m, methods) < 0) {
      Py_DECREF(m);
      return nullptr;
    }
  if (add_chain_constants(m) < 0 || add_stream_constants(m) < 0 ||
      add_stream_loop_constants(m) < 0 || add_ik_constants(m) < 0) {
    Py_DECREF(m);
    return nullptr;
  }
  return m;
}
