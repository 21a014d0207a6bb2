// apps.cpp - the application's execution modules (exec.h), registered at
// start. The Application and Visualization panels (teach, calib, gvf) add
// their modules here, one line each.
#include "apps_modules.hpp"
#include "console.hpp"

void console_apps_register(console *c)
{
  exec_register(c, make_teach_module(""));   // consoleapps: teach.h, docs/console.md "Teaching"
  exec_register(c, make_calib_module());     // consoleapps: calibrate_tool.hpp
  exec_register(c, make_gvf_module());       // consoleapps: gvf_preview.h
}
