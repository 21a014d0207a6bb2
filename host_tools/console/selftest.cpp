// selftest.cpp - the `selftest` panel (only with --selftest): an execution
// module whose task counts for `seconds` (default 2) in ten steps with
// progress, and fails if asked (`fail: true`); with `blank: true` it blanks
// the motion widgets while it runs. It exists to test exec.h's rules from a
// browser (tests/console/): a new task of a panel ends its old one, panels
// run in parallel, every task ends cleanly.
#include "console.hpp"

namespace {
class count_task : public exec_task {
 public:
  count_task(double s, bool fail) : s_(s), fail_(fail) {}
  exec_result run(const exec_context &ctx, std::string *text) override
  {
    for (int i = 1; i <= 10; i++) {
      if (!ctx.sleep(s_ / 10)) {
        *text = "stopped at step " + std::to_string(i);
        return EXEC_STOPPED;
      }
      ctx.progress(i / 10.0, "step " + std::to_string(i));
    }
    *text = fail_ ? "failed as asked" : "counted to 10";
    return fail_ ? EXEC_FAILED : EXEC_DONE;
  }

 private:
  double s_;
  bool fail_;
};

class selftest_module : public exec_module {
 public:
  explicit selftest_module(const char *panel) : panel_(panel) {}
  const char *panel() const override { return panel_; }
  std::unique_ptr<exec_task> on_message(const exec_context &, const nlohmann::json &m) override
  {
    if (m.value("action", "") != "run") throw std::runtime_error("actions: run, stop");
    blank_ = m.value("blank", false);
    return std::make_unique<count_task>(m.value("seconds", 2.0), m.value("fail", false));
  }
  bool blanks_motion() const override { return blank_; }

 private:
  const char *panel_;
  std::atomic<bool> blank_{false};
};
}  // namespace

void console_selftest_register(console *c)
{
  exec_register(c, std::make_unique<selftest_module>("selftest"));
  exec_register(c, std::make_unique<selftest_module>("selftest2"));
}
