/* A stand-in "controller" for the qemu test of tools/sim (test_sim_tool.py qemu), compiled for
 * aarch64 by the test. It opens a UDP socket on the LCM port (what tools/sim waits for before
 * starting the plant), prints its command line, answers nothing, and exits 0 on SIGTERM. */
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

static volatile sig_atomic_t stop;
static void on_term(int sig)
{
    (void)sig;
    stop = 1;
}

int main(int argc, char **argv)
{
    struct sockaddr_in a;
    int one = 1, i;
    int s = socket(AF_INET, SOCK_DGRAM, 0);
    setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons(7667);
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    if (bind(s, (struct sockaddr *)&a, sizeof a) != 0) {
        perror("bind");
        return 1;
    }
    signal(SIGTERM, on_term);
    printf("fake aarch64 controller:");
    for (i = 1; i < argc; i++)
        printf(" %s", argv[i]);
    printf("\n");
    fflush(stdout);
    while (!stop)
        pause();
    printf("fake aarch64 controller summary: stopped by SIGTERM\n");
    return 0;
}
