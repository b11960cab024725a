# The two commands of the README. Both install the missing Debian packages first.
.PHONY: deps bench test lint

deps:
	@bash scripts/install-deps.sh

# The standard suite with Ipopt: every model and criterion, the thesis' tables.
bench: deps
	cargo run --release -p bench -- --backend ipopt

# The whole test suite.
test: deps
	cargo test --workspace

lint: deps
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
