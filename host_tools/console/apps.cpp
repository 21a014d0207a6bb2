// apps.cpp - the application's execution modules (exec.h), registered at
// start. The Application and Visualization panels (teach, calib, gvf) add
// their modules here, one line each.
#include "console.hpp"

void console_apps_register(console *c)
{
  (void)c;
  // exec_register(c, std::make_unique<teach_module>());   (consoleapps)
}
