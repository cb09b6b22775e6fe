# Documentation: README.md, ARCHITECTURE.md, docs/ and the headers in include/.
#
#   make test-docs   every relative link (Markdown links and images, `*.md` paths named
#                    in the headers) points at a file that exists and, into a Markdown
#                    file, at a heading it has. python3 standard library only.
#                    The Rust examples of README and docs/ run as doctests in
#                    `cargo test --workspace` (ri-core, ri-tests).

TEST_TARGETS += test-docs

.PHONY: test-docs

test-docs:
	python3 tests/docs/check_links.py $(CURDIR)
