// A shared library that is not a graspflow plugin: no `graspflow_plugin` entry point.
extern "C" int some_other_function() {
  return 42;
}
