#pragma once
/// Counts every global operator new in the test binary (realtime-safety tests).
namespace test_support {
long allocation_count();
}
