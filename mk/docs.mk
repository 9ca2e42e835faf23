# The program of docs/getting-started.md is compiled through pkg-config
# against the staged install and run, so the page cannot drift from the API.
.PHONY: test-docs-start
test-docs-start: $(B)/stage/.stamp
	@mkdir -p $(B)/docs
	@awk '/^```c$$/ {on=1; next} /^```/ {on=0} on' docs/getting-started.md > $(B)/docs/getting_started.c
	@$(CC) -std=c11 -Wall -Wextra -pedantic -Werror $(B)/docs/getting_started.c -o $(B)/docs/getting_started \
	  $$($(PKGCFG) --cflags --libs granula) -Wl,-rpath,$(STAGE)/lib -lm
	@$(B)/docs/getting_started > $(B)/docs/getting_started.out
	@echo "docs/getting-started.md: program compiles and runs ($$(wc -l < $(B)/docs/getting_started.out) lines of output)"
EXTRA_CHECKS += test-docs-start

# The C blocks of docs/restart.md form one program (functions, then main):
# compiled with -Werror through pkg-config against the staged install and run
# in $(B)/docs, so the restart page cannot drift from the API.
.PHONY: test-docs-restart
test-docs-restart: $(B)/stage/.stamp
	@mkdir -p $(B)/docs
	@awk '/^```c$$/ {on=1; next} /^```/ {on=0} on' docs/restart.md > $(B)/docs/restart_md.c
	@$(CC) -std=c11 -Wall -Wextra -pedantic -Werror $(B)/docs/restart_md.c -o $(B)/docs/restart_md \
	  $$($(PKGCFG) --cflags --libs granula) -Wl,-rpath,$(STAGE)/lib -lm
	@cd $(B)/docs && ./restart_md > restart_md.out
	@echo "docs/restart.md: program compiles and runs ($$(cat $(B)/docs/restart_md.out))"
EXTRA_CHECKS += test-docs-restart
