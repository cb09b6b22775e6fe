# Documentation: README.md, ARCHITECTURE.md, docs/ and the headers in include/.
#
#   make test-docs   every relative link (Markdown links and images, `*.md` paths named
#                    in the headers) points at a file that exists and, into a Markdown
#                    file, at a heading it has. python3 standard library only.
#                    The Rust examples of README and docs/ run as doctests in
#                    `cargo test --workspace` (ri-core, ri-tests).
#   make test-bad-input  every row of docs/bad-input.md names a test that exists

TEST_TARGETS += test-docs test-bad-input

.PHONY: test-docs test-bad-input

test-docs:
	python3 tests/docs/check_links.py $(CURDIR)

# docs/bad-input.md: at least 30 rows, and every test a row names exists (a renamed
# or deleted test fails here, so the table cannot drift from the tests).
test-bad-input:
	python3 tests/docs/check_bad_input.py $(CURDIR)
