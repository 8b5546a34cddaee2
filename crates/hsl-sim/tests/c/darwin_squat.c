/* A robot program in the Darwin-OP framework's pattern, in plain C on POSIX (a serial port through termios, as
 * the framework's LinuxCM730 opens /dev/ttyUSB0, or a TCP socket): every cycle one Protocol 1.0
 * SYNC_WRITE of the 20 goal positions, then one BULK_READ of the 20 servos' present positions, the CM730's gyro
 * and accelerometer and the two FSR boards. The goals come from a plan file (the squat), so that the program
 * knows nothing of the simulator.
 *
 * usage: darwin_squat DEVICE PLAN       a serial port (e.g. the pty `hsl-sim serve` prints), raw, 1 Mbaud
 *        darwin_squat HOST PORT PLAN    a TCP address
 * PLAN:  n id_1 .. id_n            the servos
 *        m p_gain id_1 .. id_m     the servos whose P gain is set first
 *        cycles                    then one line of n goal positions [ticks] per cycle
 * Prints one line per cycle: the n present positions [ticks] read back, then the sum of the 8 FSR counts.
 * Exit status: 0 done, 1 bad usage or plan, 2 connection or protocol failure (a missing or corrupt packet). */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#define MAX_SERVOS 32

static int sock = -1; /* the serial port or the socket */
static unsigned char rx[8192];
static size_t rx_len = 0;

static void fail(const char *what) {
    fprintf(stderr, "darwin_squat: %s\n", what);
    exit(2);
}

static void send_packet(unsigned char id, unsigned char inst, const unsigned char *params, size_t n) {
    unsigned char p[512];
    size_t k = 0;
    unsigned sum = 0;
    if (n + 6 > sizeof p) fail("packet too long");
    p[k++] = 0xFF;
    p[k++] = 0xFF;
    p[k++] = id;
    p[k++] = (unsigned char)(n + 2);
    p[k++] = inst;
    memcpy(p + k, params, n);
    k += n;
    for (size_t i = 2; i < k; i++) sum += p[i];
    p[k++] = (unsigned char)~sum;
    for (size_t off = 0; off < k;) {
        ssize_t w = write(sock, p + off, k - off);
        if (w <= 0) fail("write");
        off += (size_t)w;
    }
}

/* Reads one status packet (checksum checked); returns its ID, and copies up to `cap` parameter bytes. */
static int read_status(unsigned char *params, size_t cap, size_t *n_params, unsigned char *error) {
    for (;;) {
        /* Find a complete packet in the buffer. */
        size_t i = 0;
        while (i + 1 < rx_len && !(rx[i] == 0xFF && rx[i + 1] == 0xFF)) i++;
        if (i > 0) {
            memmove(rx, rx + i, rx_len - i);
            rx_len -= i;
        }
        if (rx_len >= 4) {
            size_t len = rx[3];
            size_t total = len + 4;
            if (len < 2) fail("bad status length");
            if (rx_len >= total) {
                unsigned sum = 0;
                for (size_t k = 2; k < total - 1; k++) sum += rx[k];
                if ((unsigned char)~sum != rx[total - 1]) fail("status checksum");
                int id = rx[2];
                *error = rx[4];
                *n_params = len - 2 < cap ? len - 2 : cap;
                memcpy(params, rx + 5, *n_params);
                memmove(rx, rx + total, rx_len - total);
                rx_len -= total;
                return id;
            }
        }
        struct pollfd pfd = {sock, POLLIN, 0};
        if (poll(&pfd, 1, 2000) <= 0) fail("status packet timed out");
        ssize_t r = read(sock, rx + rx_len, sizeof rx - rx_len);
        if (r <= 0) fail("connection closed");
        rx_len += (size_t)r;
    }
}

static void write_byte(unsigned char id, unsigned char addr, unsigned char value) {
    unsigned char p[2] = {addr, value}, buf[8], err;
    size_t n;
    send_packet(id, 0x03, p, 2);
    if (read_status(buf, sizeof buf, &n, &err) != id || err != 0) fail("WRITE status");
}

/* Opens a serial port as LinuxCM730 does: raw 8N1, no flow control, 1 Mbaud (B1000000). */
static int open_serial(const char *path) {
    int fd = open(path, O_RDWR | O_NOCTTY);
    if (fd < 0) return -1;
    struct termios t;
    if (tcgetattr(fd, &t) != 0) return -1;
    memset(&t, 0, sizeof t);
    t.c_cflag = CS8 | CLOCAL | CREAD;
    t.c_iflag = IGNPAR;
    t.c_cc[VTIME] = 0;
    t.c_cc[VMIN] = 0;
    cfsetispeed(&t, B1000000);
    cfsetospeed(&t, B1000000);
    if (tcsetattr(fd, TCSANOW, &t) != 0) return -1;
    tcflush(fd, TCIFLUSH);
    return fd;
}

static int open_tcp(const char *host, const char *port) {
    struct sockaddr_in addr;
    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    addr.sin_port = htons((unsigned short)atoi(port));
    if (inet_pton(AF_INET, host, &addr.sin_addr) != 1) return -1;
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0 || connect(fd, (struct sockaddr *)&addr, sizeof addr) != 0) return -1;
    int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return fd;
}

int main(int argc, char **argv) {
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: darwin_squat DEVICE PLAN | darwin_squat HOST PORT PLAN\n");
        return 1;
    }
    const char *plan_path = argv[argc - 1];
    FILE *plan = fopen(plan_path, "r");
    if (!plan) {
        perror(plan_path);
        return 1;
    }
    int n, m, p_gain, cycles, ids[MAX_SERVOS], gain_ids[MAX_SERVOS];
    if (fscanf(plan, "%d", &n) != 1 || n < 1 || n > MAX_SERVOS) return 1;
    for (int i = 0; i < n; i++)
        if (fscanf(plan, "%d", &ids[i]) != 1) return 1;
    if (fscanf(plan, "%d %d", &m, &p_gain) != 2 || m < 0 || m > MAX_SERVOS) return 1;
    for (int i = 0; i < m; i++)
        if (fscanf(plan, "%d", &gain_ids[i]) != 1) return 1;
    if (fscanf(plan, "%d", &cycles) != 1 || cycles < 1) return 1;

    sock = argc == 3 ? open_serial(argv[1]) : open_tcp(argv[1], argv[2]);
    if (sock < 0) {
        perror(argv[1]);
        fail(argc == 3 ? "open serial port" : "connect");
    }

    /* The framework's start: the CM730's Dynamixel power on, then the leg gains. */
    write_byte(200, 24, 1);
    for (int i = 0; i < m; i++) write_byte((unsigned char)gain_ids[i], 28, (unsigned char)p_gain);

    /* BULK_READ: 0x00, then (length, id, address) per device. */
    unsigned char bulk[3 * MAX_SERVOS + 16];
    size_t nb = 0;
    bulk[nb++] = 0;
    for (int i = 0; i < n; i++) {
        bulk[nb++] = 2;
        bulk[nb++] = (unsigned char)ids[i];
        bulk[nb++] = 36;
    }
    const unsigned char boards[9] = {12, 200, 38, 10, 111, 26, 10, 112, 26};
    memcpy(bulk + nb, boards, sizeof boards);
    nb += sizeof boards;

    for (int c = 0; c < cycles; c++) {
        unsigned char sync[2 + 3 * MAX_SERVOS];
        size_t ns = 0;
        sync[ns++] = 30;
        sync[ns++] = 2;
        for (int i = 0; i < n; i++) {
            int goal;
            if (fscanf(plan, "%d", &goal) != 1 || goal < 0 || goal > 4095) return 1;
            sync[ns++] = (unsigned char)ids[i];
            sync[ns++] = (unsigned char)(goal & 0xFF);
            sync[ns++] = (unsigned char)(goal >> 8);
        }
        send_packet(0xFE, 0x83, sync, ns);
        send_packet(0xFE, 0x92, bulk, nb);
        int present[MAX_SERVOS];
        long fsr = 0;
        for (int k = 0; k < n + 3; k++) {
            unsigned char params[16], err;
            size_t np;
            int id = read_status(params, sizeof params, &np, &err);
            if (err != 0) fail("status error in the bulk read");
            if (k < n) {
                if (id != ids[k] || np != 2) fail("bulk read order");
                present[k] = params[0] | params[1] << 8;
            } else if (id == 111 || id == 112) {
                for (int s = 0; s < 4; s++) fsr += params[2 * s] | params[2 * s + 1] << 8;
            }
        }
        for (int i = 0; i < n; i++) printf("%d ", present[i]);
        printf("%ld\n", fsr);
    }
    fclose(plan);
    close(sock);
    return 0;
}
