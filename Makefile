# Convenience targets; each goes through ./raapwaste, which sets up what is missing first.
.PHONY: run test bench setup
run:
	./raapwaste run
test:
	./raapwaste test
bench:
	./raapwaste bench
setup:
	python3 tools/bootstrap.py
