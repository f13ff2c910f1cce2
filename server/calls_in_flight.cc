#include "server/calls_in_flight.h"

namespace trowel::server {

// Lives exactly as long as its call: gRPC creates one when the call reaches the server and
// deletes it with the call's context.
class CountingInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit CountingInterceptor(CallsInFlight* calls) : calls_(calls) { calls_->Enter(); }
  ~CountingInterceptor() override { calls_->Leave(); }
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    methods->Proceed();
  }

 private:
  CallsInFlight* calls_;
};

namespace {

class CountingFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit CountingFactory(CallsInFlight* calls) : calls_(calls) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo*) override {
    return new CountingInterceptor(calls_);
  }

 private:
  CallsInFlight* calls_;
};

}  // namespace

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> CallsInFlight::Counter() {
  return std::make_unique<CountingFactory>(this);
}

void CallsInFlight::Enter() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++calls_;
}

void CallsInFlight::Leave() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (--calls_ == 0) none_.notify_all();
}

bool CallsInFlight::WaitForNone(std::chrono::system_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return none_.wait_until(lock, deadline, [this] { return calls_ == 0; });
}

int CallsInFlight::count() {
  std::lock_guard<std::mutex> lock(mutex_);
  return calls_;
}

}  // namespace trowel::server
