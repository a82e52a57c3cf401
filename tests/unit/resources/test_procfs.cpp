#include <doctest/doctest.h>

#include "crvios/host/resources/procfs.hpp"

using namespace crvios::resources;

TEST_CASE("cpuinfo: processors, model clock, cpu MHz") {
  const std::string text =
      "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Core(TM) i3-4010U CPU @ 1.70GHz\n"
      "cpu MHz\t\t: 798.120\n\nprocessor\t: 1\nmodel name\t: Intel(R) Core(TM) i3-4010U CPU @ 1.70GHz\n"
      "cpu MHz\t\t: 1700.000\n\n";
  const CpuInfo i = parse_cpuinfo(text);
  CHECK(i.processors == 2);
  REQUIRE(i.model_ghz);
  CHECK(*i.model_ghz == doctest::Approx(1.7));
  REQUIRE(i.max_cpu_mhz);
  CHECK(*i.max_cpu_mhz == doctest::Approx(1700.0));

  // A VM without a clock in the model name; an ARM board without cpu MHz.
  const CpuInfo vm = parse_cpuinfo("processor : 0\nmodel name : AMD EPYC\ncpu MHz : 2096.019\n");
  CHECK(vm.processors == 1);
  CHECK_FALSE(vm.model_ghz);
  CHECK(*vm.max_cpu_mhz == doctest::Approx(2096.019));
  const CpuInfo arm = parse_cpuinfo("processor : 0\nBogoMIPS : 108.00\nprocessor : 1\nprocessor : 2\nprocessor : 3\n");
  CHECK(arm.processors == 4);
  CHECK_FALSE(arm.max_cpu_mhz);
  CHECK(*parse_cpuinfo("model name : Weird CPU @ 800MHz\n").model_ghz == doctest::Approx(0.8));
  CHECK_FALSE(parse_cpuinfo("model name : Weird CPU @ fast\n").model_ghz);
}

TEST_CASE("cpuinfo: the first processor's model name, family and model") {
  const CpuInfo i = parse_cpuinfo(
      "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 49\nmodel name\t: AMD EPYC\n"
      "processor\t: 1\ncpu family\t: 25\nmodel\t\t: 1\nmodel name\t: Other\n");
  CHECK(i.model_name == "AMD EPYC");
  REQUIRE(i.family);
  CHECK(*i.family == 23);
  REQUIRE(i.model);
  CHECK(*i.model == 49);
  // An ARM board: neither.
  const CpuInfo arm = parse_cpuinfo("processor : 0\nBogoMIPS : 108.00\nCPU part : 0xd08\n");
  CHECK(arm.model_name.empty());
  CHECK_FALSE(arm.family);
  CHECK_FALSE(arm.model);
  CHECK_FALSE(parse_cpuinfo("cpu family : many\n").family);
}

TEST_CASE("/proc/stat: per-core lines and usage between two readings") {
  const std::string a =
      "cpu  300 0 100 1000 20 0 5 0 0 0\ncpu0 100 0 50 500 10 0 0 0 0 0\ncpu1 200 0 50 500 10 0 5 0 0 0\nintr 1 2 3\n";
  const std::string b =
      "cpu  400 0 120 1100 20 0 5 0 0 0\ncpu0 110 0 50 580 10 0 0 0 0 0\ncpu1 290 0 70 520 10 0 5 0 0 0\nintr 1 2 3\n";
  const auto c1a = parse_proc_stat(a, 1), c1b = parse_proc_stat(b, 1);
  REQUIRE(c1a);
  REQUIRE(c1b);
  CHECK(c1a->total == 765);
  CHECK(c1a->busy == 255);  // total - idle - iowait
  // cpu1: busy +110 of +130 jiffies.
  CHECK(usage_percent(*c1a, *c1b) == doctest::Approx(100.0 * 110 / 130));
  // cpu0: busy +10 of +90.
  CHECK(usage_percent(*parse_proc_stat(a, 0), *parse_proc_stat(b, 0)) == doctest::Approx(100.0 * 10 / 90));
  // Aggregate line; "cpu" must not match "cpu0".
  CHECK(parse_proc_stat(a, -1)->total == 1425);
  CHECK_FALSE(parse_proc_stat(a, 2));
  CHECK_FALSE(parse_proc_stat("cpu3 1 2\n", 3));
  CHECK(usage_percent(*c1a, *c1a) == 0.0);
}

TEST_CASE("cpu spec: measured here, overrides applied") {
  const crvios_cpu_spec m = measure_cpu_spec();
  CHECK(m.cores >= 1);
  CHECK(m.freq_max_ghz > 0.1);
  CHECK(m.freq_min_ghz <= m.freq_max_ghz);
  CpuOverride o;
  o.cores = 4;
  o.freq_max_ghz = 1.5;
  const crvios_cpu_spec e = apply_override(m, o);
  CHECK(e.cores == 4);
  CHECK(e.freq_max_ghz == 1.5);
  CHECK(e.freq_min_ghz <= 1.5);
  CHECK_FALSE(read_khz_file_as_ghz("/nonexistent/cpuinfo_max_freq"));
}
