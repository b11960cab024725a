# The two commands of the README. Both install the missing Debian packages first.
.PHONY: deps peer-deps bench race test lint

deps:
	@bash scripts/install-deps.sh

# The bench's CasADi peer alone (pip: casadi==3.8.2, numpy); `make deps` includes it.
peer-deps:
	@bash crates/bench/peer/install.sh

# The race against CasADi + Ipopt on the arm (issue targets: N_t = 32 and 512).
race: deps
	cargo run --release -p bench -- --backend ipopt --model arm_sagittal --model arm_horizontal_small --model arm_horizontal_large --criterion cc --no-variants --grid 32,512 --peer casadi

# The standard suite with Ipopt: every model and criterion, the thesis' tables,
# and the pictures: out/bench/index.html links a report of every solve.
bench: deps
	cargo run --release -p bench -- --backend ipopt --report out/bench

# The whole test suite, then the build without native libraries (pure-Rust
# SQP and factorisation only): it must build, list the native backends as
# unavailable and run the SQP's and the factorisation's own tests.
test: deps
	cargo test --workspace
	CARGO_TARGET_DIR=target/pure cargo build --release --no-default-features -p optcon -p bench
	./target/pure/release/bench --backend all --model arm_horizontal_small --criterion cc
	CARGO_TARGET_DIR=target/pure cargo test --no-default-features -p sparse -p sqp

lint: deps
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
